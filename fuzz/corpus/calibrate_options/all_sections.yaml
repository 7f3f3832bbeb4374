survey:
  bias: per-anchor
  range_sigma: 0.07
  estimate_tag_offset: false
imu_static:
  min_initial_rest_s: 2.5
  threshold_factors: [3, 5]
  estimate_gyro_matrix: false
flight:
  keyframe_dt: 0.2
  loss: cauchy
