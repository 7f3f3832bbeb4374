# The 20 s helix on SMC+SMC (true state) over +-20 % true mass and inertia:
# the sweep that docs/BENCHMARKS.md times (`quadsmc sweep --config helix_mass`).
schema: quadsmc.sweep/1
seed: 1
samples: 10000
scenarios: [helix]
gains: paper_smc
vary:
  mass: {uniform: [-20, 20], unit: pct}
  inertia: {uniform: [-20, 20]}
limits:
  max_position_rms_last_half_m: 0.10
  max_attitude_rms_last_half: 0.10
  max_tilt_deg: 60
