# The flight the walk-through tunes for (README.md, "Your own vehicle"): the
# user's vehicle on ESTIMATED state (UWB ranges and IMU through the tightly
# coupled EKF) in the room of my_site_survey.yaml. `quadsmc tune --calibration`
# replaces these anchors, range biases, range noise and tag lever arm by the
# calibrated ones, and `--vehicle` the vehicle by the identified one.
name: my_site_flight
vehicle: my_quad.yaml
controller: smc
gains: paper_smc
duration_s: 15
trajectory: {type: helix, radius_m: 1.0, omega_radps: 0.8, z0_m: 0.8, climb_mps: 0.05, yaw_rate_radps: 0.5}
initial_state: {position_m: [1.0, 0, 0.8], velocity_mps: [0, 0.8, 0.05]}   # on the reference: no take-off transient
metrics: {settle_band_m: 0.2, within_band_m: 0.2}
state: estimated
estimation:
  seed: 1
  estimator: ekf_ranges
  attitude: complementary
  sensors:
    imu: {rate_hz: 1000}
    uwb:
      rate_hz: 100
      noise_variance_m2: 0.0025
      tag_offset_m: [0.03, -0.02, 0.08]
      anchors:
        - {id: 1, position_m: [-2.5, -2.0, 0.2], range_bias_m: 0.05}
        - {id: 2, position_m: [2.5, -2.0, 2.4], range_bias_m: -0.03}
        - {id: 3, position_m: [2.5, 2.0, 0.3], range_bias_m: 0.08}
        - {id: 4, position_m: [-2.5, 2.0, 2.2], range_bias_m: 0.02}
        - {id: 5, position_m: [0.0, -2.0, 1.3], range_bias_m: -0.04}
        - {id: 6, position_m: [0.0, 2.0, 1.1], range_bias_m: 0.06}
