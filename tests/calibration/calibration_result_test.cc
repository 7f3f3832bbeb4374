#include "quadsmc/calibration/calibration_result.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

namespace quadsmc::calibration {
namespace {

namespace fs = std::filesystem;

TEST(CalibrationResult, LeavesOutWhatWasNotEstimated) {
  CalibrationResult r;
  r.method = "survey";
  AnchorEstimate a;
  a.id = 3;
  a.p_WA = {1.0, 2.0, 0.1 + 0.2};  // not exactly 0.3: must round-trip exactly
  a.position_sigma_m = {0.01, 0.02, 0.03};
  r.anchors.push_back(a);
  const YAML::Node y = YAML::Load(CalibrationYaml(r));
  ASSERT_TRUE(y["anchors"]);
  EXPECT_EQ(y["anchors"][0]["id"].as<int>(), 3);
  EXPECT_EQ(y["anchors"][0]["position_m"][2].as<double>(), 0.1 + 0.2);
  EXPECT_FALSE(y["anchors"][0]["range_bias_m"]);  // no bias in the model: left out, not 0
  EXPECT_FALSE(y["imu"]);
  EXPECT_FALSE(y["range_model"]);

  ImuEstimate imu;
  imu.accel_bias_B_mps2 = Eigen::Vector3d(0.1, 0.2, 0.3);
  imu.accel_matrix = Eigen::Matrix3d::Identity() * 1.01;
  r.imu = imu;
  r.anchors.clear();
  const YAML::Node y2 = YAML::Load(CalibrationYaml(r));
  EXPECT_FALSE(y2["anchors"]);
  EXPECT_FALSE(y2["imu"]["gyro_bias_radps"]);
  EXPECT_FALSE(y2["imu"]["gyro_matrix"]);
  EXPECT_EQ(y2["imu"]["accel_matrix"][1][1].as<double>(), 1.01);
  EXPECT_EQ(y2["imu"]["accel_bias_mps2"][2].as<double>(), 0.3);
}

}  // namespace
}  // namespace quadsmc::calibration
