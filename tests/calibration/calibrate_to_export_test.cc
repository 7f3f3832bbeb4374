// End to end: the YAML that `calibrate` writes is what `export` reads.
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "apps/calibrate_run.h"
#include "quadsmc/firmware/exporter.h"
#include "quadsmc/io/calibration_file.h"
#include "tests/common/synthetic_log.h"

namespace quadsmc::calibration {
namespace {

namespace fs = std::filesystem;

std::map<std::string, nlohmann::json> ExportedValues(const std::string& calibration_path) {
  firmware::ExportOptions o;
  o.gains = "paper_smc";
  o.calibration = calibration_path;
  const firmware::ExportResult r = firmware::BuildExport(o);
  const nlohmann::json man = nlohmann::json::parse(r.files.at("quadsmc_manifest.json"));
  std::map<std::string, nlohmann::json> by;
  for (const auto& v : man["values"]) by[v["name"].get<std::string>()] = v["value"];
  return by;
}

TEST(CalibrateToExport, SurveyAndImuResultsReachTheFirmwareHeader) {
  const fs::path dir = fs::temp_directory_path() / ("quadsmc_cal2export_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // GIVEN a real `calibrate` run on a simulated survey and one on a simulated IMU session
  SyntheticSurveyOptions so;
  so.duration = 30.0;
  // A logged lever arm 8 cm off, so that the chosen model carries a tag offset to export.
  so.tag_offset_error_B = {0.0, 0.0, 0.08};
  io::WriteFlightLog(MakeSurveyLog(so).log, (dir / "survey").string());
  apps::CalibrateOptions co;
  co.log_dir = (dir / "survey").string();
  co.out_path = (dir / "survey.yaml").string();
  apps::RunCalibrate(co);
  SyntheticStaticImuOptions io_opt;
  io_opt.n_poses = 14;
  io::WriteFlightLog(MakeStaticImuLog(io_opt), (dir / "imu").string());
  co.log_dir = (dir / "imu").string();
  co.out_path = (dir / "imu.yaml").string();
  apps::RunCalibrate(co);

  // WHEN exported with each file
  const io::CalibrationFile survey = io::ReadCalibrationFile((dir / "survey.yaml").string());
  const io::CalibrationFile imu = io::ReadCalibrationFile((dir / "imu.yaml").string());
  const auto sv = ExportedValues((dir / "survey.yaml").string());
  const auto iv = ExportedValues((dir / "imu.yaml").string());
  fs::remove_all(dir);

  // THEN every calibrated value is in the header as its float32
  ASSERT_FALSE(survey.anchors.empty());
  for (std::size_t i = 0; i < survey.anchors.size(); ++i) {
    const std::string pre = "anchors[" + std::to_string(i) + "].";
    EXPECT_EQ(sv.at(pre + "id").get<int>(), survey.anchors[i].id);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(sv.at(pre + "position_W_m")[k].get<double>(),
                static_cast<double>(static_cast<float>(survey.anchors[i].p_WA_m[k])));
    }
    EXPECT_EQ(sv.at(pre + "has_position_sigma").get<int>(), 1);
  }
  ASSERT_TRUE(survey.range_model && survey.range_model->residual_sigma_m);
  ASSERT_TRUE(survey.range_model->tag_offset_B_m);
  EXPECT_EQ(sv.at("estimator.tag_offset_B_m")[2].get<double>(),
            static_cast<double>(static_cast<float>((*survey.range_model->tag_offset_B_m)[2])));
  EXPECT_EQ(sv.count("range_model.tag_anisotropy_B_m"), survey.range_model->tag_anisotropy_B_m ? 1u : 0u);
  EXPECT_FALSE(survey.imu);  // a survey estimates no IMU: the section stays absent
  EXPECT_EQ(sv.count("imu.gyro_bias_B_radps"), 0u);

  ASSERT_TRUE(imu.imu && imu.imu->gyro_bias_B_radps && imu.imu->accel_matrix);
  EXPECT_TRUE(imu.anchors.empty());
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(iv.at("imu.gyro_bias_B_radps")[k].get<double>(),
              static_cast<double>(static_cast<float>((*imu.imu->gyro_bias_B_radps)[k])));
  }
  EXPECT_EQ(iv.at("imu.accel_matrix")[0].get<double>(),
            static_cast<double>(static_cast<float>((*imu.imu->accel_matrix)(0, 0))));
}

TEST(CalibrateToExport, TheTagAnisotropyReachesTheFileAndTheFirmwareHeader) {
  const fs::path dir = fs::temp_directory_path() / ("quadsmc_cal2export_aniso_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // GIVEN a simulated survey whose tag antenna has a direction-dependent delay,
  // calibrated by `calibrate` with the anisotropy model
  SyntheticSurveyOptions so;
  so.duration = 30.0;
  so.anisotropy_sigma = 0.03;
  io::WriteFlightLog(MakeSurveyLog(so).log, (dir / "survey").string());
  apps::CalibrateOptions co;
  co.log_dir = (dir / "survey").string();
  co.out_path = (dir / "survey.yaml").string();
  co.survey.select_model = false;
  co.survey.estimate_anisotropy = true;
  apps::RunCalibrate(co);
  // WHEN the file is read and exported
  const io::CalibrationFile cal = io::ReadCalibrationFile((dir / "survey.yaml").string());
  const auto values = ExportedValues((dir / "survey.yaml").string());
  fs::remove_all(dir);
  // THEN the file holds the field and its sigmas, and the header its float32 values
  ASSERT_TRUE(cal.range_model && cal.range_model->tag_anisotropy_B_m && cal.range_model->tag_anisotropy_sigma_m);
  EXPECT_GT(cal.range_model->tag_anisotropy_B_m->norm(), 0.0);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(values.at("range_model.tag_anisotropy_B_m")[k].get<double>(),
              static_cast<double>(static_cast<float>((*cal.range_model->tag_anisotropy_B_m)[k])));
    EXPECT_EQ(values.at("range_model.tag_anisotropy_sigma_m")[k].get<double>(),
              static_cast<double>(static_cast<float>((*cal.range_model->tag_anisotropy_sigma_m)[k])));
  }
}

}  // namespace
}  // namespace quadsmc::calibration
