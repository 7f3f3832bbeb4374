# A realistic 2 kg, 0.2 m-arm quadrotor: inertia near m l^2 (0.08 kg m^2) as for a
# frame with the mass in motors, battery and hub; thrust-to-weight 2:1 with real
# per-motor limits, so saturation happens in aggressive transients.
name: quad_2kg_realistic
mass_kg: 2.0
arm_length_m: 0.20
inertia_kgm2: [0.035, 0.035, 0.06]
drag_Ns_per_m: [0.10, 0.10, 0.15]
yaw_moment_per_thrust_m: 0.016
gravity_mps2: 9.81
motors:
  limits: true
  thrust_min_N: 0.3
  thrust_max_N: 9.8
