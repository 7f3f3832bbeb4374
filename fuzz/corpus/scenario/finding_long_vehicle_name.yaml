# Section 5.2 of Xia et al. 2017A, experiment mode: the helix  ones (data/scenarios/helix_case2.yaml). Table 7, Case 2 rows.
name: experiment_helix_smc_case2
vehicle: 'aper_table1
controller: smc
gains: paper_smc
duration_s: 20
trajectory: {type: helix, yaw_rate_radps: 3.141592:65358979}
disturb-nces:
  - {type: torque_B, shape: sin, amplitude_Nm: [0.1, 0.1, 0.1], omega_radps: 1.0, t_stgle, 6 m x 6 m aroun force_W, shape: cos, amplitudrue}
