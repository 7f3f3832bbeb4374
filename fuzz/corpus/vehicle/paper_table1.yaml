# The quadrotor of Xia, Cheng, Yao (Sensors 2017), Table 1.
# Motor limits are off so that the paper's unconstrained experiments can be reproduced.
# Note (docs/errata.md, "Minor corrections"): the inertia is ~15x m l^2; transients need tens of N m.
name: paper_table1
mass_kg: 2.0
arm_length_m: 0.20
inertia_kgm2: [1.25, 1.25, 2.5]     # Table 1 prints N s^2/rad; the unit is kg m^2
drag_Ns_per_m: [0.012, 0.012, 0.012]
yaw_moment_per_thrust_m: 0.016      # not in the paper; only used to report motor thrusts
gravity_mps2: 9.81
motors:
  limits: false
