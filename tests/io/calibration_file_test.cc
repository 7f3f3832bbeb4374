#include "quadsmc/io/calibration_file.h"

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "quadsmc/io/input_error.h"
#include "tests/common/random_states.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

fs::path TempFile(const std::string& name) {
  return fs::temp_directory_path() / ("quadsmc_calfile_" + name + std::to_string(::getpid()) + ".yaml");
}

CalibrationFile RoundTrip(const CalibrationFile& f, const std::string& name) {
  const fs::path p = TempFile(name);
  std::ofstream(p) << CalibrationYaml(f);
  CalibrationFile back = ReadCalibrationFile(p.string());
  fs::remove(p);
  return back;
}

TEST(CalibrationFile, WriterAndReaderRoundTripEveryValueExactly) {
  // GIVEN files with random values, and every optional value present or absent
  estimation::Rng rng(7);
  const auto u = [&rng] { return test::UniformIn(rng, -3.0, 3.0); };
  const auto pos = [&rng] { return test::UniformIn(rng, 1e-4, 0.5); };
  const auto vec = [&rng] { return test::UniformVec3(rng, -3.0, 3.0); };
  const auto svec = [&rng] { return test::UniformVec3(rng, 1e-4, 0.5); };
  for (int trial = 0; trial < 8; ++trial) {
    const bool on = trial % 2 == 0;
    CalibrationFile f;
    f.method = "survey";
    for (int a = 0; a < 3; ++a) {
      CalibratedAnchor c;
      c.id = 10 * a + trial;
      c.p_WA_m = vec();
      if (on || a == 1) c.range_bias_m = u();
      if (on) c.range_bias_sigma_m = pos();
      if (a != 2) c.position_sigma_m = svec();
      f.anchors.push_back(c);
    }
    CalibratedRangeModel r;
    r.residual_sigma_m = pos();
    if (on) {
      r.scale = 1e-3 * u();
      r.scale_sigma = 1e-4;
      r.tag_offset_B_m = vec();
    }
    if (trial % 3 != 0) {
      r.tag_anisotropy_B_m = 0.02 * test::UniformMatrix<TagAnisotropy>(rng, -1.0, 1.0);
      if (trial % 3 == 1)
        r.tag_anisotropy_sigma_m = 0.01 * (test::UniformMatrix<TagAnisotropy>(rng, -1.0, 1.0).array().abs() + 0.1);
    }
    f.range_model = r;
    if (trial % 4 < 2) {
      CalibratedImu m;
      m.gyro_bias_B_radps = 1e-2 * vec();
      if (on) m.accel_bias_sigma_mps2 = svec();
      m.accel_bias_B_mps2 = 0.1 * vec();
      m.accel_matrix = Eigen::Matrix3d::Identity() + 0.01 * test::UniformMatrix<Eigen::Matrix3d>(rng, -1.0, 1.0);
      f.imu = m;
    }
    // WHEN written and read back
    const CalibrationFile b = RoundTrip(f, std::to_string(trial));
    // THEN every value is the same double and every absent value is absent
    EXPECT_EQ(b.method, f.method);
    ASSERT_EQ(b.anchors.size(), f.anchors.size());
    for (std::size_t a = 0; a < f.anchors.size(); ++a) {
      EXPECT_EQ(b.anchors[a].id, f.anchors[a].id);
      EXPECT_EQ(b.anchors[a].p_WA_m, f.anchors[a].p_WA_m);
      EXPECT_EQ(b.anchors[a].range_bias_m, f.anchors[a].range_bias_m);
      EXPECT_EQ(b.anchors[a].range_bias_sigma_m, f.anchors[a].range_bias_sigma_m);
      EXPECT_EQ(b.anchors[a].position_sigma_m, f.anchors[a].position_sigma_m);
    }
    ASSERT_TRUE(b.range_model);
    EXPECT_EQ(b.range_model->residual_sigma_m, r.residual_sigma_m);
    EXPECT_EQ(b.range_model->scale, r.scale);
    EXPECT_EQ(b.range_model->scale_sigma, r.scale_sigma);
    EXPECT_EQ(b.range_model->tag_offset_B_m, r.tag_offset_B_m);
    EXPECT_FALSE(b.range_model->tag_offset_sigma_m);
    EXPECT_EQ(b.range_model->tag_anisotropy_B_m, r.tag_anisotropy_B_m);
    EXPECT_EQ(b.range_model->tag_anisotropy_sigma_m, r.tag_anisotropy_sigma_m);
    ASSERT_EQ(b.imu.has_value(), f.imu.has_value());
    if (f.imu) {
      EXPECT_EQ(b.imu->gyro_bias_B_radps, f.imu->gyro_bias_B_radps);
      EXPECT_FALSE(b.imu->gyro_bias_sigma_radps);
      EXPECT_EQ(b.imu->accel_bias_B_mps2, f.imu->accel_bias_B_mps2);
      EXPECT_EQ(b.imu->accel_bias_sigma_mps2, f.imu->accel_bias_sigma_mps2);
      EXPECT_EQ(b.imu->accel_matrix, f.imu->accel_matrix);
      EXPECT_FALSE(b.imu->gyro_matrix);  // absent: identity assumed, never written as one
    }
  }
}

TEST(CalibrationFile, SigmasTheDataLeaveUndeterminedAreWrittenAsNotEstimated) {
  // GIVEN a result whose covariance was rank-deficient: NaN sigmas beside finite values
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CalibrationFile f;
  f.method = "survey";
  CalibratedAnchor a;
  a.id = 3;
  a.p_WA_m = {1.0, 2.0, 0.5};
  a.range_bias_m = 0.04;
  a.range_bias_sigma_m = nan;
  a.position_sigma_m = Eigen::Vector3d(0.01, nan, 0.02);
  f.anchors.push_back(a);
  CalibratedRangeModel r;
  r.residual_sigma_m = 0.05;
  r.scale = 1e-3;
  r.scale_sigma = nan;
  r.tag_offset_B_m = Eigen::Vector3d(0.0, 0.0, 0.1);
  r.tag_offset_sigma_m = Eigen::Vector3d::Constant(nan);
  f.range_model = r;
  // WHEN written and read back (the strict reader refuses a NaN sigma)
  const CalibrationFile b = RoundTrip(f, "nan_sigmas");
  // THEN the values are kept and each undetermined sigma is absent, as for a value not estimated
  ASSERT_EQ(b.anchors.size(), 1u);
  EXPECT_EQ(b.anchors[0].range_bias_m, a.range_bias_m);
  EXPECT_FALSE(b.anchors[0].range_bias_sigma_m);
  EXPECT_FALSE(b.anchors[0].position_sigma_m);
  ASSERT_TRUE(b.range_model);
  EXPECT_EQ(b.range_model->scale, r.scale);
  EXPECT_FALSE(b.range_model->scale_sigma);
  EXPECT_EQ(b.range_model->tag_offset_B_m, r.tag_offset_B_m);
  EXPECT_FALSE(b.range_model->tag_offset_sigma_m);
}

TEST(CalibrationFile, RefusesBadFilesWithFileLineAndField) {
  const fs::path p = TempFile("bad");
  std::ofstream(p) << "anchors:\n  - id: 1\n    position_m: [0, 0, 0]\n  - id: 1\n    position_m: [1, 0, 0]\n";
  try {
    ReadCalibrationFile(p.string());
    FAIL() << "duplicate id accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(p.string() + ":4"), std::string::npos) << m;
    EXPECT_NE(m.find("id"), std::string::npos) << m;
  }
  fs::remove(p);
}

TEST(CalibrationFile, RefusesMalformedAnisotropyWithFileLineAndField) {
  // GIVEN a valid range model, then one anisotropy line that is wrong in one way
  const std::string head = "range_model:\n  residual_sigma_m: 0.07\n";
  const std::vector<std::pair<std::string, std::string>> rows = {
      {"  tag_anisotropy_B_m: [0.01, 0.02, 0.0, 0.01]\n", "expected 5 numbers"},
      {"  tag_anisotropy_B_m: [0.01, 0.02, 0.0, 0.01, 0.0, 0.1]\n", "expected 5 numbers"},
      {"  tag_anisotropy_B_m: 0.01\n", "expected a list"},
      {"  tag_anisotropy_B_m: [0.01, .nan, 0.0, 0.01, 0.0]\n", "tag_anisotropy_B_m[1]"},
      {"  tag_anisotropy_B_m: [0.01, abc, 0.0, 0.01, 0.0]\n", "tag_anisotropy_B_m[1]"},
      {"  tag_anisotropy_B_m: [0, 0, 0, 0, 0]\n  tag_anisotropy_sigma_m: [0.01, -0.01, 0, 0, 0]\n", ">= 0"},
      {"  tag_anisotropy_sigma_m: [0.01, 0.01, 0, 0, 0]\n", "without tag_anisotropy_B_m"},
  };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const fs::path p = TempFile("aniso" + std::to_string(i));
    std::ofstream(p) << head << rows[i].first;
    // WHEN read, THEN refused at line 3 (or 4 for the sigma after the field), naming the field and the reason
    try {
      ReadCalibrationFile(p.string());
      ADD_FAILURE() << "accepted: " << rows[i].first;
    } catch (const InputError& e) {
      const std::string m = e.what();
      const bool sigma_line = rows[i].first.find("\n  tag_anisotropy_sigma_m") != std::string::npos;
      EXPECT_NE(m.find(p.string() + (sigma_line ? ":4" : ":3")), std::string::npos) << m;
      EXPECT_NE(m.find("range_model.tag_anisotropy"), std::string::npos) << m;
      EXPECT_NE(m.find(rows[i].second), std::string::npos) << m;
    }
    fs::remove(p);
  }
}

TEST(CalibrationFile, RefusesKeysOfEarlierVersionsNamingTheKeyWithItsUnit) {
  // GIVEN files that use a key renamed to carry its unit, on line 3 of its section
  struct Renamed {
    std::string head, old_key, new_key, field;
  };
  const std::string anchor = "anchors:\n  - id: 1\n";
  const std::vector<Renamed> cases = {
      {anchor, "position", "position_m", "anchors[0].position"},
      {anchor, "range_bias", "range_bias_m", "anchors[0].range_bias"},
      {anchor, "range_bias_sigma", "range_bias_sigma_m", "anchors[0].range_bias_sigma"},
      {anchor, "position_sigma", "position_sigma_m", "anchors[0].position_sigma"},
      {"range_model:\n  scale: 0.001\n", "tag_offset_B", "tag_offset_B_m", "range_model.tag_offset_B"},
      {"range_model:\n  scale: 0.001\n", "tag_offset_sigma", "tag_offset_sigma_m", "range_model.tag_offset_sigma"},
      {"imu:\n  gyro_matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n", "gyro_bias", "gyro_bias_radps", "imu.gyro_bias"},
      {"imu:\n  gyro_matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n", "gyro_bias_sigma", "gyro_bias_sigma_radps",
       "imu.gyro_bias_sigma"},
      {"imu:\n  gyro_matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n", "accel_bias", "accel_bias_mps2", "imu.accel_bias"},
      {"imu:\n  gyro_matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n", "accel_bias_sigma", "accel_bias_sigma_mps2",
       "imu.accel_bias_sigma"},
  };
  const fs::path p = TempFile("renamed");
  for (const auto& [head, old_key, new_key, field] : cases) {
    const std::string indent = head == anchor ? "    " : "  ";
    std::ofstream(p) << head << indent << old_key << ": [0.1, 0.2, 0.3]\n";
    // WHEN read THEN the old key's line is named with the new key
    try {
      ReadCalibrationFile(p.string());
      ADD_FAILURE() << old_key << " accepted";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(p.string() + ":3"), std::string::npos) << m;
      EXPECT_NE(m.find("'" + field + "'"), std::string::npos) << m;
      EXPECT_NE(m.find("renamed to '" + new_key + "'"), std::string::npos) << m;
    }
  }
  fs::remove(p);
}

}  // namespace
}  // namespace quadsmc::io
