# Section 4.2.2, Case 1: model uncertainty on the helix. +0.5 kg at t = 8 s (docs/errata.md
# reads "0.5 m" as +0.5 kg) and +10 % inertia ("0.1 I_i") at t = 16 s. The
# controller keeps its nominal model. Table 4, Case 1 rows.
name: helix_case1
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 20
trajectory: {type: helix, yaw_rate_radps: 3.14159265358979}
disturbances:
  - {type: mass_step, t_s: 8, delta_kg: 0.5}
  - {type: inertia_step, t_s: 16, delta_fraction: 0.1}
