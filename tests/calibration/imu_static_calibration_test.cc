#include "quadsmc/calibration/imu_static_calibration.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "tests/common/synthetic_log.h"

namespace quadsmc::calibration {
namespace {

namespace fs = std::filesystem;

// 4 sigma by the estimate's own covariance: false failure rate < 1e-4 per entry.
constexpr double kSigmas = 4.0;

SyntheticStaticImuOptions DefectiveImu() {
  SyntheticStaticImuOptions o;
  o.seed = 42;
  // Upper-triangular accel matrix: the calibrated frame is the accelerometer's.
  o.accel_matrix << 1.04, 0.01, -0.015,  //
      0.0, 0.97, 0.02,                   //
      0.0, 0.0, 1.02;
  o.accel_bias_mps2 = {0.3, -0.2, 0.5};
  o.gyro_matrix << 1.05, 0.02, -0.01,  //
      -0.015, 0.96, 0.01,              //
      0.02, -0.01, 1.03;
  o.gyro_bias_radps = {0.01, -0.02, 0.015};
  return o;
}

TEST(ImuStaticCalibration, DetectsEveryStaticPoseOfASyntheticSession) {
  const SyntheticStaticImuOptions o = DefectiveImu();
  const io::FlightLog log = MakeStaticImuLog(o);
  const ImuStaticOutput out = RunImuStaticCalibration(log, ImuStaticOptions{});
  // The initial rest plus one interval per pose, no more, no fewer.
  EXPECT_EQ(static_cast<int>(out.diagnostics.intervals.size()), o.n_poses + 1);
}

TEST(ImuStaticCalibration, RecoversSyntheticDefects) {
  // GIVEN a 30-pose session of an IMU with known bias, scale and misalignment
  const SyntheticStaticImuOptions o = DefectiveImu();
  const io::FlightLog log = MakeStaticImuLog(o);
  // WHEN calibrated with the full model
  const ImuStaticOutput out = RunImuStaticCalibration(log, ImuStaticOptions{});
  const ImuEstimate& e = *out.result.imu;
  ASSERT_TRUE(e.accel_matrix && e.gyro_matrix && e.accel_bias_B_mps2 && e.gyro_bias_B_radps);
  // THEN biases are within 4 sigma of the truth, and the sigmas are what the
  // noise allows: gyro bias = mean over every static sample, white noise only
  // here, so sigma = gyro_noise / sqrt(samples) within the 20 % spread of a
  // 31-cluster standard error (the larger of the two estimates is reported).
  const double white_se = o.gyro_noise_radps / std::sqrt(static_cast<double>(out.diagnostics.gyro_bias_samples));
  // 30 s rest + 30 poses x 4 s = 15000 samples, less up to 4 half windows
  // (detector + trim, 200 samples) per interval: > 8500, 3.5x the 10 s rest alone.
  EXPECT_GT(out.diagnostics.gyro_bias_samples, 8500);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR((*e.gyro_bias_B_radps)[k], o.gyro_bias_radps[k], kSigmas * e.gyro_bias_sigma_radps[k]);
    EXPECT_GE(e.gyro_bias_sigma_radps[k], 0.95 * white_se);
    EXPECT_LT(e.gyro_bias_sigma_radps[k], 1.5 * white_se);
    EXPECT_NEAR((*e.accel_bias_B_mps2)[k], o.accel_bias_mps2[k], kSigmas * e.accel_bias_sigma_mps2[k]);
    EXPECT_LT(e.accel_bias_sigma_mps2[k], 5e-3);
  }
  // Accel matrix: a pose mean of ~300 samples has noise 0.01/sqrt(300) = 6e-4
  // m/s^2, i.e. 6e-5 relative to g; 30 poses for 9 unknowns. 1e-3 is > 10x that.
  EXPECT_LT((*e.accel_matrix - o.accel_matrix).cwiseAbs().maxCoeff(), 1e-3);
  // Gyro matrix: per motion the angle random walk is 0.002 * sqrt(0.01 * 2 s)
  // = 3e-4 rad over a turn of ~2 rad (1.5e-4 relative); 1e-3 is > 5x that.
  EXPECT_LT((*e.gyro_matrix - o.gyro_matrix).cwiseAbs().maxCoeff(), 1e-3);
  // The residual drops to the noise of a pose mean (6e-4 m/s^2 per axis).
  EXPECT_LT(out.diagnostics.accel_rms_after, 2e-3);
  EXPECT_GT(out.diagnostics.accel_rms_before, 0.1);
  EXPECT_LT(out.diagnostics.gyro_angle_rms_after, 1e-3);  // [rad]
}

TEST(ImuStaticCalibration, BiasOnlyModelLeavesOutMatricesAndCannotFitScaleErrors) {
  const io::FlightLog log = MakeStaticImuLog(DefectiveImu());
  ImuStaticOptions opt;
  opt.estimate_accel_matrix = false;
  opt.estimate_gyro_matrix = false;
  const ImuStaticOutput out = RunImuStaticCalibration(log, opt);
  EXPECT_FALSE(out.result.imu->accel_matrix.has_value());  // identity assumed, not written
  EXPECT_FALSE(out.result.imu->gyro_matrix.has_value());
  // Scale errors of 2-4 % of g (0.2-0.4 m/s^2) cannot be absorbed by a bias.
  EXPECT_GT(out.diagnostics.accel_rms_after, 0.05);
}

TEST(ImuStaticCalibration, RefusesTooFewPoses) {
  SyntheticStaticImuOptions o = DefectiveImu();
  o.n_poses = 5;
  try {
    RunImuStaticCalibration(MakeStaticImuLog(o), ImuStaticOptions{});
    FAIL() << "5 poses accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("static poses"), std::string::npos) << e.what();
  }
}

TEST(ImuStaticCalibration, DetectsShortAndLongInitialRests) {
  // GIVEN sessions whose initial rest lasts 1.5 s to 40 s
  for (double rest : {1.5, 4.0, 12.0, 40.0}) {
    SyntheticStaticImuOptions o = DefectiveImu();
    o.initial_static = rest;
    // WHEN calibrated with the defaults (no rest length given)
    const ImuStaticOutput out = RunImuStaticCalibration(MakeStaticImuLog(o), ImuStaticOptions{});
    // THEN the detected rest is the true one within one variance window (1 s:
    // the detector cannot place the start of a motion better than that) and
    // every pose is still found.
    EXPECT_NEAR(out.diagnostics.initial_rest_s, rest, 1.0) << rest;
    EXPECT_EQ(static_cast<int>(out.diagnostics.intervals.size()), o.n_poses + 1) << rest;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR((*out.result.imu->gyro_bias_B_radps)[k], o.gyro_bias_radps[k],
                  kSigmas * out.result.imu->gyro_bias_sigma_radps[k]);
    }
  }
}

TEST(ImuStaticCalibration, RefusesASessionWithoutInitialRestAndSaysWhatItFound) {
  // GIVEN a session that starts in motion: drop the 30 s rest and the first 1 s of the first turn
  const SyntheticStaticImuOptions o = DefectiveImu();
  io::FlightLog log = MakeStaticImuLog(o);
  const double t_cut = o.initial_static + 0.5 * o.motion_duration;
  std::erase_if(log.imu, [&](const io::ImuSample& s) { return s.t_s < t_cut; });
  try {
    RunImuStaticCalibration(log, ImuStaticOptions{});
    FAIL() << "a session starting in motion was accepted";
  } catch (const io::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no initial rest"), std::string::npos) << msg;
    // The first pose starts 1 s after the cut, once the turn ends.
    EXPECT_NE(msg.find("first still stretch"), std::string::npos) << msg;
  }
}

// Real Xsens data (BSD, imu_tk test data; excerpt in tests/calibration/data).
// Reference (data README): a full model reaches 0.0017 m/s^2 RMS on the whole
// session; a bias-only model cannot go below 0.75 (scale factors ~8 % off).
fs::path ExcerptFolder() {
  const fs::path dir = fs::temp_directory_path() / ("quadsmc_xsens_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::copy_file(fs::path(QUADSMC_SOURCE_DIR) / "tests/calibration/data/xsens_static_excerpt.csv", dir / "imu.csv",
                fs::copy_options::overwrite_existing);
  std::ofstream(dir / "log.yaml") << "gravity: 9.81744\n";
  return dir;
}

TEST(ImuStaticCalibration, XsensExcerptReachesReferenceResidual) {
  const fs::path dir = ExcerptFolder();
  const io::FlightLog log = io::ReadFlightLog(dir.string());
  const ImuStaticOutput full = RunImuStaticCalibration(log, ImuStaticOptions{});
  ImuStaticOptions bias_only;
  bias_only.estimate_accel_matrix = false;
  const ImuStaticOutput bias = RunImuStaticCalibration(log, bias_only);
  fs::remove_all(dir);
  EXPECT_GE(full.diagnostics.intervals.size(), 12u);
  EXPECT_LT(full.diagnostics.accel_rms_after, 0.0017);  // the reference figure
  // 14 poses instead of 40: the bias-only floor is lower than 0.75, still > 300x the full model.
  EXPECT_GT(bias.diagnostics.accel_rms_after, 0.5);
  // Scale factors ~8 % below 1 (the nominal conversion overstates the range).
  for (int k = 0; k < 3; ++k) EXPECT_NEAR((*full.result.imu->accel_matrix)(k, k), 0.92, 0.02);
  // Gyro calibration brings the carried gravity direction to within 1 deg.
  EXPECT_LT(full.diagnostics.gyro_angle_rms_after, 1.0 * M_PI / 180.0);
  EXPECT_GT(full.diagnostics.gyro_angle_rms_before, 10.0 * M_PI / 180.0);
}

TEST(ImuStaticCalibration, XsensFullSessionMatchesTheExcerpt) {
  const std::string dir = std::string(QUADSMC_SHARED_DIR) + "/data/imu-tk-xsens";
  if (!fs::exists(dir + "/imu.csv"))
    GTEST_SKIP() << "optional real data absent: " << dir
                 << " (the imu_tk Xsens session; see tests/calibration/data/README.md)";
  const ImuStaticOptions opt;  // the 40 s initial rest is detected
  const ImuStaticOutput full = RunImuStaticCalibration(io::ReadFlightLog(dir), opt);
  EXPECT_LT(full.diagnostics.accel_rms_after, 0.0017);
  ImuStaticOptions bias_only = opt;
  bias_only.estimate_accel_matrix = false;
  EXPECT_GE(RunImuStaticCalibration(io::ReadFlightLog(dir), bias_only).diagnostics.accel_rms_after, 0.75);
  // The excerpt's estimate agrees with the full session's within 5 combined sigma.
  const fs::path ex = ExcerptFolder();
  const ImuStaticOutput part = RunImuStaticCalibration(io::ReadFlightLog(ex.string()), ImuStaticOptions{});
  fs::remove_all(ex);
  for (int k = 0; k < 3; ++k) {
    const double s = std::hypot(full.result.imu->accel_bias_sigma_mps2[k], part.result.imu->accel_bias_sigma_mps2[k]);
    EXPECT_NEAR((*full.result.imu->accel_bias_B_mps2)[k], (*part.result.imu->accel_bias_B_mps2)[k], 5.0 * s);
  }
}

}  // namespace
}  // namespace quadsmc::calibration
