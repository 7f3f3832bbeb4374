# Section 4.2.2, Case 2: bounded disturbances on the helix. 0.1 sin(t) on the inner
# loop from t = 8 s (read as a body torque of 0.1 sin(t) N m per axis) and 0.1 cos(t)
# on the outer loop from t = 16 s (read as a world force of 0.1 cos(t) N per axis).
# Table 4, Case 2 rows.
name: helix_case2
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 20
trajectory: {type: helix, yaw_rate_radps: 3.14159265358979}
disturbances:
  - {type: torque_B, shape: sin, amplitude_Nm: [0.1, 0.1, 0.1], omega_radps: 1.0, t_start_s: 8}
  - {type: force_W, shape: cos, amplitude_N: [0.1, 0.1, 0.1], omega_radps: 1.0, t_start_s: 16}
