# Sensor models and estimators: part of quadsmc_core (Eigen + std only).
target_sources(quadsmc_core PRIVATE
  complementary_filter.cc
  estimation_spec.cc
  ekf.cc
  imu_model.cc
  multilateration.cc
  range_kf.cc
  uwb_model.cc
)
