# The survey flight of the walk-through (README.md, "Your own vehicle"): the
# user's vehicle flies a slow helix through a 5 m x 4 m room whose six UWB
# anchors sit at heights between 0.2 and 2.4 m (not the paper's floor
# rectangle). `quadsmc simulate --flight-log` records ranges, IMU, motion-capture
# truth and a tape-measured anchor prior (10 cm); `quadsmc calibrate --method
# survey` estimates the anchors, their range biases and the tag lever arm.
name: my_site_survey
vehicle: my_quad.yaml
controller: smc
gains: paper_smc
duration_s: 30
trajectory: {type: helix, radius_m: 1.2, omega_radps: 0.6, z0_m: 0.6, climb_mps: 0.04, yaw_rate_radps: 0.4}
initial_state: {position_m: [1.2, 0, 0.6]}
estimation:
  seed: 11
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
  flight_log: {anchor_prior_sigma_m: 0.1}
