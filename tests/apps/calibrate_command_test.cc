#include "apps/calibrate_run.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include "apps/command.h"
#include "tests/common/synthetic_log.h"

namespace quadsmc::apps {
namespace {

using calibration::MakeStaticImuLog;
using calibration::MakeSurveyLog;
using calibration::SyntheticStaticImuOptions;
using calibration::SyntheticSurveyOptions;

namespace fs = std::filesystem;

class CalibrateCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("quadsmc_calibrate_" + std::string(info->name()) + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override { fs::remove_all(dir_); }

  CalibrateOptions Options(const std::string& log) const {
    CalibrateOptions o;
    o.log_dir = (dir_ / log).string();
    o.out_path = (dir_ / "out" / "calibration.yaml").string();
    return o;
  }
  // RunCalibrate's outcome as main() reports it: the exit code, with the
  // one-line error in err_ (the same mapping as the program's, apps/command.cc).
  int Run(const CalibrateOptions& o) {
    out_.str("");
    err_.str("");
    return RunWithExitCodes(
        [&] {
          const CalibrateSummary s = RunCalibrate(o);
          out_ << s.method << "\n";
          return kExitSuccess;
        },
        err_);
  }
  int FilesInOut() const {
    int n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_ / "out")) ++n;
    return n;
  }
  void WriteSurvey(const std::string& name, SyntheticSurveyOptions so = {}) {
    so.duration = 30.0;
    io::WriteFlightLog(MakeSurveyLog(so).log, (dir_ / name).string());
  }
  fs::path dir_;
  std::ostringstream out_, err_;
};

TEST_F(CalibrateCommandTest, AutoPicksSurveyAndWritesResultAndReport) {
  WriteSurvey("log");
  ASSERT_EQ(Run(Options("log")), 0) << err_.str();
  const YAML::Node y = YAML::LoadFile((dir_ / "out" / "calibration.yaml").string());
  EXPECT_EQ(y["method"].as<std::string>(), "survey");
  ASSERT_EQ(y["anchors"].size(), 8u);
  EXPECT_EQ(y["anchors"][0]["id"].as<int>(), 10);
  EXPECT_EQ(y["anchors"][0]["position_sigma_m"].size(), 3u);
  EXPECT_FALSE(y["imu"]);  // not estimated by a survey: left out
  ASSERT_TRUE(fs::exists(dir_ / "out" / "calibration.report.md"));
  // The default chooses the range model and the report says which, and why.
  std::ifstream report(dir_ / "out" / "calibration.report.md");
  const std::string md((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("## Model selection"), std::string::npos);
  EXPECT_NE(md.find("**chosen**"), std::string::npos);
  EXPECT_EQ(FilesInOut(), 2);  // no temporaries left
  EXPECT_NE(out_.str().find("survey"), std::string::npos);
}

TEST_F(CalibrateCommandTest, ImuStaticFolderGivesOnlyAnImuSection) {
  SyntheticStaticImuOptions so;
  so.accel_bias_mps2 = {0.1, 0.2, -0.1};
  io::WriteFlightLog(MakeStaticImuLog(so), (dir_ / "imu").string());
  CalibrateOptions o = Options("imu");
  o.report_path = (dir_ / "out" / "r.md").string();
  ASSERT_EQ(Run(o), 0) << err_.str();
  const YAML::Node y = YAML::LoadFile(o.out_path);
  EXPECT_EQ(y["method"].as<std::string>(), "imu-static");
  EXPECT_FALSE(y["anchors"]);
  EXPECT_NEAR(y["imu"]["accel_bias_mps2"][1].as<double>(), 0.2, 0.01);  // noise floor ~1e-3 m/s^2
  EXPECT_TRUE(y["imu"]["gyro_matrix"]);
  EXPECT_TRUE(fs::exists(o.report_path));
}

TEST_F(CalibrateCommandTest, BadInputExitsTwoAndWritesNothing) {
  WriteSurvey("log");
  {
    std::ofstream f(dir_ / "log" / "uwb.csv", std::ios::app);
    f << "1000,10,-1.5\n";
  }
  EXPECT_EQ(Run(Options("log")), kExitBadInput);
  EXPECT_NE(err_.str().find("uwb.csv:"), std::string::npos) << err_.str();
  EXPECT_NE(err_.str().find("range"), std::string::npos) << err_.str();
  const std::string msg = err_.str();
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1);  // one line
  EXPECT_EQ(FilesInOut(), 0);
}

TEST_F(CalibrateCommandTest, CollinearAnchorsAreRefusedAndNothingIsWritten) {
  SyntheticSurveyOptions so;
  so.collinear_anchors = true;
  so.prior_error = 0.0;
  WriteSurvey("log", so);
  EXPECT_EQ(Run(Options("log")), kExitBadInput);
  EXPECT_NE(err_.str().find("collinear"), std::string::npos) << err_.str();
  EXPECT_EQ(FilesInOut(), 0);
}

TEST_F(CalibrateCommandTest, AutoPicksFlightWithoutTruthAndWritesAnchorsAndImuBiases) {
  SyntheticSurveyOptions so;
  so.duration = 15.0;
  io::FlightLog log = MakeSurveyLog(so).log;
  log.truth.reset();
  io::WriteFlightLog(log, (dir_ / "flight").string());
  ASSERT_EQ(Run(Options("flight")), 0) << err_.str();
  const YAML::Node y = YAML::LoadFile((dir_ / "out" / "calibration.yaml").string());
  EXPECT_EQ(y["method"].as<std::string>(), "flight");
  EXPECT_EQ(y["anchors"].size(), 8u);
  EXPECT_TRUE(y["imu"]["gyro_bias_radps"]);
  EXPECT_TRUE(y["imu"]["accel_bias_mps2"]);
  EXPECT_FALSE(y["imu"]["accel_matrix"]);  // not estimated by flight: left out
  EXPECT_EQ(FilesInOut(), 2);
}

TEST_F(CalibrateCommandTest, UwbWithoutTruthOrImuIsRefused) {
  SyntheticSurveyOptions so;
  so.duration = 5.0;
  so.imu_rate_hz = 0.0;
  io::FlightLog log = MakeSurveyLog(so).log;
  log.truth.reset();
  io::WriteFlightLog(log, (dir_ / "bare").string());
  EXPECT_EQ(Run(Options("bare")), kExitBadInput);
  EXPECT_NE(err_.str().find("truth.csv"), std::string::npos) << err_.str();
  EXPECT_EQ(FilesInOut(), 0);
}

TEST_F(CalibrateCommandTest, UnknownMethodAndMissingOutputFolder) {
  WriteSurvey("log");
  CalibrateOptions o = Options("log");
  o.method = "magic";
  EXPECT_EQ(Run(o), kExitBadInput);
  EXPECT_EQ(FilesInOut(), 0);
  // A missing output folder is created, as for every command's --out.
  o.method = "survey";
  o.out_path = (dir_ / "nowhere" / "c.yaml").string();
  EXPECT_EQ(Run(o), kExitSuccess) << err_.str();
  EXPECT_TRUE(fs::exists(dir_ / "nowhere" / "c.yaml"));
  EXPECT_TRUE(fs::exists(dir_ / "nowhere" / "c.report.md"));
  // An output path that names a folder is refused before anything (the
  // report beside it included) is written.
  o.out_path = (dir_ / "out").string();
  EXPECT_EQ(Run(o), kExitBadInput);
  EXPECT_NE(err_.str().find("is a folder"), std::string::npos) << err_.str();
  EXPECT_EQ(FilesInOut(), 0);
  EXPECT_FALSE(fs::exists(dir_ / "out.report.md"));
}

TEST_F(CalibrateCommandTest, ParsesModelFlags) {
  EXPECT_EQ(ParseBiasModel("per-anchor"), BiasModel::kPerAnchor);
  EXPECT_EQ(ParseRobustLoss("cauchy"), RobustLoss::kCauchy);
  EXPECT_THROW(ParseBiasModel("each"), io::InputError);
  EXPECT_THROW(ParseRobustLoss("l1"), io::InputError);
}

}  // namespace
}  // namespace quadsmc::apps
