// A calibration file applied to an estimated-state scenario's sensors: what
// the file holds replaces the scenario's values, what it leaves out stays.
#include "quadsmc/tuning/calibrated_sensors.h"

#include <gtest/gtest.h>

namespace quadsmc::tuning {
namespace {

io::CalibrationFile FullCalibration() {
  io::CalibrationFile c;
  c.method = "survey";
  for (int i = 0; i < 4; ++i) {
    io::CalibratedAnchor a;
    a.id = 10 + i;
    a.p_WA_m = Eigen::Vector3d(i, 2.0 * i, 0.1 * i);
    if (i != 2) a.range_bias_m = 0.01 * (i + 1);
    c.anchors.push_back(a);
  }
  io::CalibratedRangeModel rm;
  rm.residual_sigma_m = 0.05;
  rm.tag_offset_B_m = Eigen::Vector3d(0.02, 0.0, 0.05);
  rm.tag_anisotropy_B_m = (io::TagAnisotropy() << 0.01, -0.02, 0.005, 0.0, 0.015).finished();
  c.range_model = rm;
  io::CalibratedImu imu;
  imu.gyro_bias_sigma_radps = Eigen::Vector3d(1e-4, 3e-4, 2e-4);
  imu.accel_bias_sigma_mps2 = Eigen::Vector3d(0.002, 0.001, 0.004);
  c.imu = imu;
  return c;
}

TEST(WithCalibration, EveryCalibratedValueReachesTheSensorsAndTheEstimator) {
  // GIVEN the default sensors and a calibration holding every section
  const EstimationSpec base;
  const io::CalibrationFile cal = FullCalibration();
  // WHEN it is applied
  const EstimationSpec e = WithCalibration(base, cal);
  // THEN the anchors are the calibrated ones (ids, positions, biases; none given: 0)
  ASSERT_EQ(e.anchors.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const auto& a = e.anchors[static_cast<std::size_t>(i)];
    EXPECT_EQ(a.id, 10 + i);
    EXPECT_EQ(a.p_WA, Eigen::Vector3d(i, 2.0 * i, 0.1 * i));
    EXPECT_EQ(a.range_bias_m, i == 2 ? 0.0 : 0.01 * (i + 1));
  }
  // the range noise is the simulated one and the one every range consumer assumes
  EXPECT_DOUBLE_EQ(e.uwb.noise_variance_m2, 0.05 * 0.05);
  EXPECT_DOUBLE_EQ(e.range_kf.measurement_variance_m2, 0.05 * 0.05);
  EXPECT_DOUBLE_EQ(e.multilateration_range_sigma_m, 0.05);
  EXPECT_EQ(e.uwb.tag_offset_B_m, Eigen::Vector3d(0.02, 0.0, 0.05));
  // the tag antenna's field: in the simulated ranges and (via uwb) in the EKF's range model
  EXPECT_EQ(e.uwb.tag_anisotropy_B_m, *cal.range_model->tag_anisotropy_B_m);
  // the turn-on bias is the residual after calibration: the largest axis sigma
  EXPECT_DOUBLE_EQ(e.imu.gyro.initial_bias_sigma, 3e-4);
  EXPECT_DOUBLE_EQ(e.imu.accel.initial_bias_sigma, 0.004);
  // and what a calibration does not measure stays
  EXPECT_EQ(e.imu.gyro.noise_density, base.imu.gyro.noise_density);
  EXPECT_EQ(e.uwb.rate_hz, base.uwb.rate_hz);
  EXPECT_EQ(e.seed, base.seed);
  EXPECT_EQ(ValidateEstimation(e), "");
}

TEST(WithCalibration, AbsentSectionsLeaveTheScenarioAsItWas) {
  // GIVEN a calibration with the IMU section only, without sigmas
  EstimationSpec base;
  base.uwb.noise_variance_m2 = 0.03;
  io::CalibrationFile cal;
  cal.imu = io::CalibratedImu{};
  cal.imu->gyro_bias_B_radps = Eigen::Vector3d(0.01, 0.0, 0.0);
  // WHEN applied THEN nothing changes: the bias is removed by the firmware and its residual is unknown
  const EstimationSpec e = WithCalibration(base, cal);
  EXPECT_EQ(e.anchors.size(), base.anchors.size());
  EXPECT_EQ(e.uwb.noise_variance_m2, 0.03);
  EXPECT_EQ(e.imu.gyro.initial_bias_sigma, base.imu.gyro.initial_bias_sigma);
}

TEST(WithCalibration, TooFewAnchorsIsAProblemOfTheAnchorsSection) {
  io::CalibrationFile cal = FullCalibration();
  cal.anchors.resize(3);
  const std::string problem = ValidateEstimation(WithCalibration(EstimationSpec{}, cal));
  ASSERT_NE(problem, "");
  EXPECT_EQ(CalibrationFieldOf(problem), "anchors");
}

}  // namespace
}  // namespace quadsmc::tuning
