# The tables of Xia, Cheng and Yao, "A Robust Inner and Outer Loop Control Method for Trajectory
# Tracking of a Quadrotor", Sensors 2017, 17(9), 2147 (doi:10.3390/s17092147), as printed.
# `quadsmc reproduce` reads this file and prints each table beside its own runs. Numbers are the
# paper's; nothing here is computed by quadsmc.
schema: quadsmc.paper_tables/1
# Table 2 (Section 4.1): inner-loop SMC gains of Cases 1-4, the same on every axis.
table2:
  - {case: 1, beta: 10, lambda: 1, gamma: 0.1}
  - {case: 2, beta: 10, lambda: 5, gamma: 0.1}
  - {case: 3, beta: 10, lambda: 1, gamma: 1}
  - {case: 4, beta: 12, lambda: 1, gamma: 0.1}
# Table 3 (Section 4.1): attitude-only experiment (eq. 35), per case: IAE and ISE of e_R1..3, ISCI of u2..u4.
table3:
  - {case: 1, iae_eR: [0.9682, 0.3469, 1.0215], ise_eR: [0.4407, 0.0845, 0.3788], isci_u: [0.3028, 0.3809, 38.9353]}
  - {case: 2, iae_eR: [0.6981, 0.3435, 0.6408], ise_eR: [0.2748, 0.1024, 0.2152], isci_u: [0.0275, 0.1890, 38.6488]}
  - {case: 3, iae_eR: [0.7641, 0.2911, 0.7862], ise_eR: [0.3699, 0.0791, 0.3035], isci_u: [0.2422, 0.3760, 38.8503]}
  - {case: 4, iae_eR: [1.2993, 0.4847, 1.3257], ise_eR: [0.5999, 0.1073, 0.5238], isci_u: [0.5210, 0.4912, 39.3407]}
# Table 4 (Section 4.2.2): helix with model uncertainty (Case 1) and disturbances (Case 2); per axis
# x, y, z the position error's MAE [m], IAE [m s] and ISE [m^2 s].
table4:
  - {case: 1, controller: pd, mae_m: [1, 0.5441, 1.0052], iae_ms: [1.2819, 0.8947, 1.1981], ise_m2s: [0.6831, 0.2843, 0.6336]}
  - {case: 1, controller: smc, mae_m: [1, 0.2608, 1.0017], iae_ms: [1.0367, 0.3024, 1.0085], ise_m2s: [0.6080, 0.0535, 0.5592]}
  - {case: 2, controller: pd, mae_m: [1, 0.5465, 1.0052], iae_ms: [1.6168, 1.2783, 1.4237], ise_m2s: [0.7109, 0.3123, 0.6357]}
  - {case: 2, controller: smc, mae_m: [1, 0.2607, 1.0017], iae_ms: [1.1433, 0.4089, 1.0469], ise_m2s: [0.6104, 0.0541, 0.5601]}
# Table 7 (Section 5.2): the helix flown in the experiment; per axis x, y, z: settling time [s],
# error range (min, max) [m], share within +-0.2 m [%], standard deviation [m].
table7:
  - {case: 1, controller: smc, settle_s: [3.39, 3.42, 4.49], min_m: [-0.25, -0.41, -0.76], max_m: [0.26, 0.31, 0.32],
     within_pct: [98.3, 95.6, 92.7], std_m: [0.0921, 0.1006, 0.1353]}
  - {case: 1, controller: pd, settle_s: [5.29, 5.30, 6.44], min_m: [-0.31, -0.72, -0.78], max_m: [0.32, 0.41, 0.42],
     within_pct: [94.3, 87.8, 89.4], std_m: [0.09724, 0.1514, 0.1396]}
  - {case: 2, controller: smc, settle_s: [3.43, 3.45, 4.53], min_m: [-0.31, -0.43, -0.77], max_m: [0.35, 0.33, 0.34],
     within_pct: [96.2, 93.8, 90.8], std_m: [0.0935, 0.1018, 0.1364]}
  - {case: 2, controller: pd, settle_s: [5.69, 5.68, 6.83], min_m: [-0.38, -0.73, -0.79], max_m: [0.45, 0.46, 0.53],
     within_pct: [88.0, 80.4, 78.2], std_m: [0.1283, 0.1698, 0.1738]}
