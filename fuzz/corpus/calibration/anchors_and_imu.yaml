# as written by quadsmc calibrate
method: survey
anchors:
  - id: 0
    position_m: [0.0, 0.0, 2.0]
    range_bias_m: 0.07
    range_bias_sigma_m: 0.004
    position_sigma_m: [0.01, 0.012, 0.02]
  - id: 3
    position_m: [4.1, 0.05, 1.95]
    position_sigma_m: [0.02, 0.02, 0.03]
imu:
  gyro_bias_radps: [0.001, -0.002, 0.0005]
  accel_bias_mps2: [0.05, -0.03, 0.12]
  accel_matrix: [[1.01, 0.002, 0], [0, 0.99, 0.001], [0, 0, 1.003]]
