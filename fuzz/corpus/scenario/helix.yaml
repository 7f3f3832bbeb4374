# Section 4.2.1 of Xia et al. 2017: p_d = (cos t, sin t, 1 + t/5), psi_d = pi t,
# from rest at the origin with psi(0) = 0 (Figure 4). SMC+SMC, Table 1 vehicle.
name: helix
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 20
rates: {outer_hz: 100, inner_hz: 1000}
trajectory: {type: helix, radius_m: 1.0, omega_radps: 1.0, z0_m: 1.0, climb_mps: 0.2, yaw_rate_radps: 3.14159265358979}
initial_state: {position_m: [0, 0, 0], rpy_rad: [0, 0, 0]}
