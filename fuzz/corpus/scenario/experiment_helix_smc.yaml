# Section 5.2 of Xia et al. 2017, experiment mode: the helix flown on ESTIMATED state
# (UWB ranges -> range KF (eq. 38) -> multilateration -> EKF (eqs. 40-47), attitude from
# the complementary filter), outer loop at the UWB rate 100 Hz, inner at the IMU rate 1 kHz.
# Case 1: nominal. Table 7, Case 1 rows, SMC + SMC.
name: experiment_helix_smc
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 20
trajectory: {type: helix, yaw_rate_radps: 3.14159265358979}
# Table 7's indices: the share within +-0.2 m, and the settling time to the same band.
metrics: {settle_band_m: 0.2, within_band_m: 0.2}
state: estimated
estimation:
  seed: 1
  estimator: ekf_position      # the paper's chain; ekf_ranges = tightly coupled
  attitude: complementary
  sensors:
    imu: {rate_hz: 1000}       # Table 5 MPU6000 defaults (docs/estimation.md)
    uwb:
      rate_hz: 100
      noise_variance_m2: 0.018   # eq. (38)
      # eq. (37)'s rectangle, 6 m x 6 m around the helix, anchors on the floor
      anchors: {rectangle: {x0_m: 6, y0_m: 6, z0_m: 0, origin_m: [-3, -3]}}
    magnetometer: {enabled: true}
