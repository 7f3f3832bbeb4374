# Section 4.2.1: the edge-on (vertical) circle, psi_d = 0, from rest at the origin
# (Figure 5). The paper gives no formula; read as radius 1 m in the x-z plane about
# (0, 0, 1) at 1 rad/s (docs/errata.md: this needs only ~6 degrees of tilt).
name: circle
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 20
trajectory: {type: circle, center_m: [0, 0, 1], radius_m: 1.0, omega_radps: 1.0, yaw_rad: 0}
initial_state: {position_m: [0, 0, 0]}
