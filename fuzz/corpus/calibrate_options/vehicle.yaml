method: vehicle
vehicle:
  window_s: 0.05
  known_mass_kg: 1.25
  estimate_products: false
