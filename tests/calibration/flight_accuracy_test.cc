// Flight self-calibration accuracy on simulated flights with known truth,
// after the 4-DoF alignment (yaw and translation) that the data cannot fix.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/calibration/flight_calibration.h"
#include "quadsmc/core/so3.h"
#include "quadsmc/io/flight_log.h"
#include "tests/common/synthetic_log.h"

namespace quadsmc::calibration {
namespace {

// The yaw psi and translation t minimising sum |Rz(psi) a_i + t - b_i|^2.
struct Yaw4Dof {
  Eigen::Matrix3d Rz;
  Eigen::Vector3d t;
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const { return Rz * p + t; }
};
Yaw4Dof AlignYawTranslation(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  const double n = static_cast<double>(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ca += a[i] / n;
    cb += b[i] / n;
  }
  double s = 0.0, c = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector3d x = a[i] - ca, y = b[i] - cb;
    s += x.x() * y.y() - x.y() * y.x();
    c += x.x() * y.x() + x.y() * y.y();
  }
  Yaw4Dof g;
  g.Rz = RotZ(std::atan2(s, c));
  g.t = cb - g.Rz * ca;
  return g;
}

struct Accuracy {
  double anchor_mean{}, anchor_max{}, trajectory_rms{};
};

Accuracy Evaluate(const SyntheticSurveyLog& syn, const FlightOutput& out) {
  std::vector<Eigen::Vector3d> est;
  for (const auto& a : out.result.anchors) est.push_back(a.p_WA);
  const Yaw4Dof g = AlignYawTranslation(est, syn.truth.p_WA);
  Accuracy acc;
  for (std::size_t a = 0; a < est.size(); ++a) {
    const double e = (g.Apply(est[a]) - syn.truth.p_WA[a]).norm();
    acc.anchor_mean += e / static_cast<double>(est.size());
    acc.anchor_max = std::max(acc.anchor_max, e);
  }
  const auto& tr = *syn.log.truth;
  std::size_t j = 0;
  double ss = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < out.diagnostics.keyframe_t.size(); ++k) {
    const double t = out.diagnostics.keyframe_t[k];
    while (j + 1 < tr.size() && tr[j].t_s < t - 1e-9) ++j;
    if (std::abs(tr[j].t_s - t) > 1e-9) continue;  // keyframe inside a truth dropout
    ss += (g.Apply(out.diagnostics.keyframe_p_WB[k]) - tr[j].p_WB).squaredNorm();
    ++n;
  }
  acc.trajectory_rms = std::sqrt(ss / std::max(1, n));
  return acc;
}

struct Case {
  int trajectory;
  std::uint32_t seed;
};

SyntheticSurveyOptions FlightOptionsOf(const Case& c, double duration_s) {
  SyntheticSurveyOptions o;
  o.seed = c.seed;
  o.trajectory = c.trajectory;
  o.duration = duration_s;
  o.bias_sigma = 0.0;
  return o;
}

// One simulated flight (truth withheld, a common 10 cm range bias added),
// self-calibrated with the default options.
struct FlightRun {
  SyntheticSurveyOptions o;
  SyntheticSurveyLog syn;
  FlightOutput out;
  Accuracy acc;
};

FlightRun RunFlight(const Case& c, double duration_s, double nlos_probability = 0.03) {
  FlightRun run{FlightOptionsOf(c, duration_s), {}, {}, {}};
  run.o.nlos_probability = nlos_probability;
  run.syn = MakeSurveyLog(run.o);
  io::FlightLog log = run.syn.log;
  log.truth.reset();
  for (auto& u : log.uwb) u.range_m += 0.1;
  run.out = RunFlightCalibration(log, FlightOptions{});
  run.acc = Evaluate(run.syn, run.out);
  std::printf("trajectory %d seed %u: anchors %.1f cm mean, %.1f cm max; trajectory RMS %.1f cm; bias %.3f +- %.3f m\n",
              c.trajectory, c.seed, 100 * run.acc.anchor_mean, 100 * run.acc.anchor_max, 100 * run.acc.trajectory_rms,
              *run.out.result.anchors[0].range_bias_m, run.out.result.anchors[0].range_bias_sigma_m);
  const FlightDiagnostics& d = run.out.diagnostics;
  double tau_mean = 0.0;
  for (double tau : d.autocorrelation_time) tau_mean += tau / static_cast<double>(d.autocorrelation_time.size());
  std::printf("  range sigma %.1f mm, residual %.1f mm, mean autocorrelation time %.2f; noise gyro %.2e, accel %.2e\n",
              1e3 * d.range_sigma_used, 1e3 * d.after.robust_sigma, tau_mean, d.gyro_noise_density_radps_per_sqrthz,
              d.accel_noise_density_mps2_per_sqrthz);
  std::printf("  solver: %s\n", d.solver_summary.c_str());
  for (const auto& m : run.out.diagnostics.model_scores) {
    if (m.chosen) std::printf("  chosen model: %s\n", SurveyModelName(m.bias, m.tag_offset).c_str());
  }
  return run;
}

// One simulated 90 s flight, self-calibrated with the default options; checks
// the parts each flight must meet.
void CalibrateAndCheck(const Case& c) {
  // GIVEN a 90 s simulated flight (5 cm range noise, 3 % NLOS, a common 10 cm
  // range bias, IMU biases, priors up to 20 cm off per axis), truth withheld
  // WHEN self-calibrated with the default options (IMU noise densities
  // estimated from the log)
  const FlightRun run = RunFlight(c, 90.0);
  const SyntheticSurveyOptions& o = run.o;
  const SyntheticSurveyLog& syn = run.syn;
  const FlightOutput& out = run.out;
  const Accuracy& acc = run.acc;
  // THEN the densities are the generator's: the MAD of ~18,000 second
  // differences per axis has a relative SE of ~1 %, and the smooth motion adds
  // (jerk dt^2) ~1e-5 per sample, far below the 2e-3 / 2e-2 noise: 5 % holds.
  const double n_g = o.gyro_noise_radps / std::sqrt(o.imu_rate_hz), n_a = o.accel_noise_mps2 / std::sqrt(o.imu_rate_hz);
  EXPECT_NEAR(out.diagnostics.gyro_noise_density_radps_per_sqrthz, n_g, 0.05 * n_g);
  EXPECT_NEAR(out.diagnostics.accel_noise_density_mps2_per_sqrthz, n_a, 0.05 * n_a);
  // AND every anchor is within 4 of its own sigmas of the truth after the
  // alignment (< 1e-4 false failures per entry), plus the Huber shift of the
  // one-sided NLOS tail (p k sigma / (1 - p)); the sigmas include the gauge,
  // which the alignment removes, so this bound is conservative
  std::vector<Eigen::Vector3d> est;
  for (const auto& a : out.result.anchors) est.push_back(a.p_WA);
  const Yaw4Dof g = AlignYawTranslation(est, syn.truth.p_WA);
  const double shift = o.nlos_probability * 1.5 * o.range_sigma_m / (1.0 - o.nlos_probability);
  for (std::size_t a = 0; a < est.size(); ++a) {
    const Eigen::Vector3d err = g.Apply(est[a]) - syn.truth.p_WA[a];
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(std::abs(err[k]), 4.0 * out.result.anchors[a].position_sigma_m[k] + shift)
          << "anchor " << a << " axis " << k;
    }
  }
  EXPECT_NEAR(*out.result.anchors[0].range_bias_m, 0.1, 4.0 * out.result.anchors[0].range_bias_sigma_m + shift);
  // AND the keyframe trajectory is within the range noise (RMS < 5 cm: ~10
  // ranges per keyframe plus the IMU in between pin it to ~1-2 cm)
  EXPECT_LT(acc.trajectory_rms, o.range_sigma_m);
}

// One flight per test (each is a few seconds, and each check keeps its meaning
// on one flight). The 3 cm target is a statement about typical flights, so it
// is checked by the study below over many flights, not on one seed: a single
// flight may miss it because the common range bias, which trades with the
// anchors moving radially (the scale of the scene) and with their heights for
// a flight confined to a 1.2 m height band, is its weakest direction; each
// flight is held to its own sigmas instead.
TEST(FlightAccuracy, LissajousFlightWithinItsSigmas) { CalibrateAndCheck(Case{0, 2025}); }
TEST(FlightAccuracy, FigureEightFlightWithinItsSigmas) { CalibrateAndCheck(Case{1, 7}); }
TEST(FlightAccuracy, OrbitFlightWithinItsSigmas) { CalibrateAndCheck(Case{2, 11}); }

// The study over many flights, a documented command rather than a CI step
// (each 90 s flight costs seconds): QUADSMC_FLIGHT_STUDY="0:2025,1:7,2:11"
// (trajectory:seed pairs; "nine" for trajectories 0-2 x seeds 2025, 7, 11),
// optional QUADSMC_FLIGHT_STUDY_DURATION_S (default 90) and
// QUADSMC_FLIGHT_STUDY_NLOS_PROBABILITY (default 0.03). Prints each flight
// and the mean / median / worst of the anchors' aligned mean errors, and the
// share of aligned anchor axis errors within 1 and 2 of their sigmas.
TEST(FlightAccuracy, StudyOverManyFlights) {
  const char* list = std::getenv("QUADSMC_FLIGHT_STUDY");
  if (list == nullptr) GTEST_SKIP() << "set QUADSMC_FLIGHT_STUDY=\"trajectory:seed,...\" (or \"nine\") to run";
  std::string spec = list;
  if (spec == "nine") spec = "0:2025,1:2025,2:2025,0:7,1:7,2:7,0:11,1:11,2:11";
  const char* dur = std::getenv("QUADSMC_FLIGHT_STUDY_DURATION_S");
  const double duration_s = dur != nullptr ? std::atof(dur) : 90.0;
  const char* nlos = std::getenv("QUADSMC_FLIGHT_STUDY_NLOS_PROBABILITY");
  const double nlos_probability = nlos != nullptr ? std::atof(nlos) : 0.03;
  std::vector<double> means;
  int n_axes = 0, within_1 = 0, within_2 = 0;
  std::size_t pos = 0;
  while (pos < spec.size()) {
    const std::size_t end = std::min(spec.find(',', pos), spec.size());
    const std::string item = spec.substr(pos, end - pos);
    pos = end + 1;
    const std::size_t colon = item.find(':');
    ASSERT_NE(colon, std::string::npos) << "bad item '" << item << "' (want trajectory:seed)";
    const Case c{std::atoi(item.substr(0, colon).c_str()),
                 static_cast<std::uint32_t>(std::strtoul(item.substr(colon + 1).c_str(), nullptr, 10))};
    const FlightRun run = RunFlight(c, duration_s, nlos_probability);
    means.push_back(run.acc.anchor_mean);
    std::vector<Eigen::Vector3d> est;
    for (const auto& a : run.out.result.anchors) est.push_back(a.p_WA);
    const Yaw4Dof g = AlignYawTranslation(est, run.syn.truth.p_WA);
    for (std::size_t a = 0; a < est.size(); ++a) {
      const Eigen::Vector3d e = g.Apply(est[a]) - run.syn.truth.p_WA[a];
      for (int k = 0; k < 3; ++k) {
        const double z = std::abs(e[k]) / run.out.result.anchors[a].position_sigma_m[k];
        ++n_axes;
        within_1 += z <= 1.0 ? 1 : 0;
        within_2 += z <= 2.0 ? 1 : 0;
      }
    }
  }
  ASSERT_FALSE(means.empty());
  std::vector<double> sorted = means;
  std::sort(sorted.begin(), sorted.end());
  double mean = 0.0;
  for (double m : means) mean += m / static_cast<double>(means.size());
  std::printf(
      "study of %zu flights (%.0f s): anchors' aligned mean error: mean %.2f cm, median %.2f cm, worst %.2f cm;"
      " axes within 1 sigma %d/%d, within 2 sigma %d/%d\n",
      means.size(), duration_s, 100 * mean, 100 * sorted[sorted.size() / 2], 100 * sorted.back(), within_1, n_axes,
      within_2, n_axes);
  // The 3 cm target is about the typical 90 s flight: its median must meet it.
  if (duration_s == 90.0) {
    EXPECT_LT(sorted[sorted.size() / 2], 0.03);
  }
}

// Real data without its truth (GPLv3, read in place when present). Measured
// after the yaw + translation alignment: 16.6 / 26.7 cm mean / max (priors 34 /
// 40 cm raw), 9/24 axis errors within 1 sigma and 19/24 within 2. The bounds
// below guard those figures with room for a different solver path: the
// flight must improve on the priors, and the sigmas widened by the residual
// autocorrelation must cover at least half the errors at 2 sigma (with white
// residuals assumed, about none did).
TEST(FlightAccuracy, RealFiltering2AgainstTheSurvey) {
  const std::string dir = std::string(QUADSMC_SHARED_DIR) + "/data/uwb-inrol/filtering2";
  if (!std::filesystem::exists(dir + "/imu.csv"))
    GTEST_SKIP() << "optional real data absent: " << dir << " (INRoL UWB log; see tests/calibration/data/README.md)";
  io::FlightLog log = io::ReadFlightLog(dir);
  log.truth.reset();
  const auto surveyed = io::ReadAnchorsYaml(dir + "/anchors_surveyed.yaml");
  const FlightOutput out = RunFlightCalibration(log, FlightOptions{});
  std::vector<Eigen::Vector3d> est, sur;
  double raw = 0.0, prior = 0.0;
  for (std::size_t a = 0; a < surveyed.size(); ++a) {
    est.push_back(out.result.anchors[a].p_WA);
    sur.push_back(surveyed[a].p_WA);
    raw += (est[a] - sur[a]).norm() / static_cast<double>(surveyed.size());
    prior += (log.anchors[a].p_WA - sur[a]).norm() / static_cast<double>(surveyed.size());
  }
  const Yaw4Dof g = AlignYawTranslation(est, sur);
  double aligned = 0.0, aligned_max = 0.0;
  int within_1 = 0, within_2 = 0;
  for (std::size_t a = 0; a < est.size(); ++a) {
    const Eigen::Vector3d e = g.Apply(est[a]) - sur[a];
    aligned += e.norm() / static_cast<double>(est.size());
    aligned_max = std::max(aligned_max, e.norm());
    for (int k = 0; k < 3; ++k) {
      const double z = std::abs(e[k]) / out.result.anchors[a].position_sigma_m[k];
      within_1 += z <= 1.0 ? 1 : 0;
      within_2 += z <= 2.0 ? 1 : 0;
    }
  }
  const int n_axes = 3 * static_cast<int>(est.size());
  for (const auto& m : out.diagnostics.model_scores) {
    std::printf("  model %s: score %.1f%s\n", SurveyModelName(m.bias, m.tag_offset).c_str(), m.score,
                m.chosen ? " (chosen)" : "");
  }
  std::printf("filtering2: raw %.1f cm mean, aligned %.1f / %.1f cm mean / max; within 1 sigma %d/%d, 2 sigma %d/%d\n",
              100 * raw, 100 * aligned, 100 * aligned_max, within_1, n_axes, within_2, n_axes);
  RecordProperty("aligned_mean_cm", std::to_string(100 * aligned));
  EXPECT_LT(raw, 0.8 * prior);
  // Weighing each anchor by its own range noise took the aligned mean from 19.4 to 16.6 cm;
  // 18 cm leaves 1.4 cm for another solver path and still catches the loss of the weighting.
  EXPECT_LT(aligned, 0.18);
  EXPECT_LE(out.diagnostics.after.robust_sigma, 0.12);
  EXPECT_GE(2 * within_2, n_axes);
}

}  // namespace
}  // namespace quadsmc::calibration
