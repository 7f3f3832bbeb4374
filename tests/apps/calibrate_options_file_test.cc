#include "apps/calibrate_options_file.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "quadsmc/io/input_error.h"

namespace quadsmc::apps {
namespace {

namespace fs = std::filesystem;

class OptionsFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("quadsmc_options_" + std::string(info->name()) + std::to_string(::getpid()) + ".yaml");
  }
  void TearDown() override { fs::remove(path_); }
  void Write(const std::string& text) const { std::ofstream(path_) << text; }
  std::string Error(CalibrateOptions& o) const {
    try {
      ApplyOptionsFile(path_.string(), o);
    } catch (const io::InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path path_;
};

TEST_F(OptionsFileTest, SurveyModelIsSelectedUnlessTheFileNamesOne) {
  CalibrateOptions o;
  Write("survey:\n  cv_folds: 4\n");
  ASSERT_EQ(Error(o), "");
  EXPECT_TRUE(o.survey.select_model);
  EXPECT_EQ(o.survey.cv_folds, 4);
  // naming a model and asking for selection: selection wins (it was asked for)
  CalibrateOptions p;
  Write("survey:\n  bias: none\n  select_model: true\n");
  ASSERT_EQ(Error(p), "");
  EXPECT_TRUE(p.survey.select_model);
  CalibrateOptions q;
  Write("survey:\n  cv_folds: 1\n");
  EXPECT_NE(Error(q).find("survey.cv_folds"), std::string::npos);
}

TEST_F(OptionsFileTest, SetsNamedOptionsOfEveryMethodAndLeavesTheRest) {
  // GIVEN a file naming some option of each method
  Write(
      "method: imu-static\n"
      "survey:\n  bias: per-anchor\n  range_sigma_m: 0.07\n  estimate_tag_offset: false\n"
      "imu_static:\n  min_initial_rest_s: 2.5\n  threshold_factors: [3, 5]\n  estimate_gyro_matrix: false\n"
      "flight:\n  keyframe_dt_s: 0.3\n  loss: cauchy\n  window_s: 0\n");
  CalibrateOptions o;
  const CalibrateOptions defaults;
  // WHEN applied
  ASSERT_EQ(Error(o), "");
  // THEN the named options change and the others keep their defaults
  EXPECT_EQ(o.method, "imu-static");
  EXPECT_EQ(o.survey.bias, BiasModel::kPerAnchor);
  EXPECT_FALSE(o.survey.select_model);  // a file that names the model forces it
  EXPECT_EQ(o.survey.range_sigma_m, 0.07);
  EXPECT_FALSE(o.survey.estimate_tag_offset);
  EXPECT_EQ(o.survey.loss, defaults.survey.loss);
  EXPECT_EQ(o.imu_static.min_initial_rest_s, 2.5);
  EXPECT_EQ(o.imu_static.threshold_factors, (std::vector<double>{3, 5}));
  EXPECT_FALSE(o.imu_static.estimate_gyro_matrix);
  EXPECT_EQ(o.imu_static.window_s, defaults.imu_static.window_s);
  EXPECT_EQ(o.flight.keyframe_dt_s, 0.3);  // not the default (0.2)
  EXPECT_EQ(o.flight.loss, RobustLoss::kCauchy);
  EXPECT_EQ(o.flight.window_s, 0.0);  // one problem (the default cuts logs over 300 s)
  EXPECT_EQ(o.flight.bias, defaults.flight.bias);
}

TEST_F(OptionsFileTest, RefusesUnknownKeysWithFileLineAndField) {
  Write("survey:\n  bias: shared\n  bias_prior: 0.1\n");
  CalibrateOptions o;
  const std::string e = Error(o);
  EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("survey.bias_prior"), std::string::npos) << e;
}

TEST_F(OptionsFileTest, RefusesRenamedKeysNamingTheNewKey) {
  // GIVEN files that still use a key renamed to carry its unit (every renamed key of every section)
  struct Renamed {
    std::string section, old_key, new_key;
  };
  const std::vector<Renamed> cases = {
      {"imu_static", "min_initial_rest", "min_initial_rest_s"},
      {"imu_static", "window", "window_s"},
      {"imu_static", "min_static_duration", "min_static_duration_s"},
      {"survey", "bias_prior_sigma", "bias_prior_sigma_m"},
      {"survey", "tag_offset_prior_sigma", "tag_offset_prior_sigma_m"},
      {"survey", "anisotropy_prior_sigma", "anisotropy_prior_sigma_m"},
      {"survey", "range_sigma", "range_sigma_m"},
      {"survey", "max_truth_gap", "max_truth_gap_s"},
      {"flight", "keyframe_dt", "keyframe_dt_s"},
      {"flight", "gyro_noise_density", "gyro_noise_density_radps_per_sqrthz"},
      {"flight", "fallback_gyro_noise_density", "fallback_gyro_noise_density_radps_per_sqrthz"},
      {"flight", "accel_noise_density", "accel_noise_density_mps2_per_sqrthz"},
      {"flight", "fallback_accel_noise_density", "fallback_accel_noise_density_mps2_per_sqrthz"},
      {"flight", "initial_static_duration", "initial_static_duration_s"},
      {"flight", "tag_offset_prior_sigma", "tag_offset_prior_sigma_m"},
      {"flight", "range_sigma", "range_sigma_m"},
      {"vehicle", "accel_bias_prior_sigma", "accel_bias_prior_sigma_mps2"},
      {"vehicle", "gyro_bias_prior_sigma", "gyro_bias_prior_sigma_radps"},
  };
  for (const auto& [section, old_key, new_key] : cases) {
    // the old key on line 3, after a valid key of the same section
    Write(section + ":\n  num_threads: 1\n  " + old_key + ": 0.5\n");
    CalibrateOptions o;
    // WHEN applied THEN the run stops at the old key's line, naming the new key
    const std::string e = Error(o);
    EXPECT_NE(e.find(":3:"), std::string::npos) << e;
    EXPECT_NE(e.find("'" + section + "." + old_key + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("renamed to '" + new_key + "'"), std::string::npos) << e;
    // AND the new key is accepted with the same value
    Write(section + ":\n  num_threads: 1\n  " + new_key + ": 0.5\n");
    CalibrateOptions renamed;
    EXPECT_EQ(Error(renamed), "") << new_key;
  }
}

TEST_F(OptionsFileTest, RefusesOutOfRangeAndUnknownValues) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"imu_static:\n  min_initial_rest_s: 0\n", "min_initial_rest_s"},
      {"imu_static:\n  threshold_factors: [0.5]\n", "threshold_factors"},
      {"imu_static:\n  min_poses: 3\n", "min_poses"},
      {"flight:\n  bias: maybe\n", "bias"},
      {"survey:\n  loss: l1\n", "loss"},
      {"method: magic\n", "method"},
  };
  for (const auto& [text, field] : cases) {
    Write(text);
    CalibrateOptions o;
    const std::string e = Error(o);
    EXPECT_NE(e.find(field), std::string::npos) << text << " -> " << e;
  }
}

TEST_F(OptionsFileTest, VehicleSectionSetsIdentificationOptions) {
  Write("method: vehicle\nvehicle:\n  window_s: 0.05\n  known_mass_kg: 1.25\n  estimate_products: false\n");
  CalibrateOptions o;
  ApplyOptionsFile(path_.string(), o);
  EXPECT_EQ(o.method, "vehicle");
  EXPECT_EQ(o.vehicle.window_s, 0.05);
  EXPECT_EQ(o.vehicle.known_mass_kg, 1.25);
  EXPECT_FALSE(o.vehicle.estimate_products);
  EXPECT_EQ(o.vehicle.drag_prior_sigma_per_s, calibration::VehicleIdOptions{}.drag_prior_sigma_per_s);
  // A bad value names the file, its line and the field.
  Write("vehicle:\n  window_s: 0.02\n  com_prior_sigma_m: -1\n");
  CalibrateOptions bad;
  const std::string e = Error(bad);
  EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("vehicle.com_prior_sigma_m"), std::string::npos) << e;
}

}  // namespace
}  // namespace quadsmc::apps
