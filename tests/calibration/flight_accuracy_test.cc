// Flight self-calibration accuracy on simulated flights with known truth,
// after the 4-DoF alignment (yaw and translation) that the data cannot fix.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/calibration/flight_calibration.h"
#include "quadsmc/calibration/synthetic_log.h"
#include "quadsmc/core/so3.h"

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
    while (j + 1 < tr.size() && tr[j].t < t - 1e-9) ++j;
    if (std::abs(tr[j].t - t) > 1e-9) continue;  // keyframe inside a truth dropout
    ss += (g.Apply(out.diagnostics.keyframe_p_WB[k]) - tr[j].p_WB).squaredNorm();
    ++n;
  }
  acc.trajectory_rms = std::sqrt(ss / std::max(1, n));
  return acc;
}

TEST(FlightAccuracyExperiment, Print) {
  const char* env = std::getenv("QUADSMC_FLIGHT_EXPERIMENT");
  if (env == nullptr) GTEST_SKIP();
  const int n_traj = std::getenv("NTRAJ") ? std::atoi(std::getenv("NTRAJ")) : 3;
  for (int traj = 0; traj < n_traj; ++traj) {
    for (std::uint32_t seed : {2025u, 7u, 11u}) {
      SyntheticSurveyOptions o;
      o.seed = seed;
      o.duration = 90.0;
      o.trajectory = traj;
      o.bias_sigma = std::atof(env);
      SyntheticSurveyLog syn = MakeSurveyLog(o);
      io::FlightLog log = syn.log;
      log.truth.reset();
      FlightOptions fo;
      if (const char* v = std::getenv("NG")) fo.gyro_noise_density = std::atof(v);
      if (const char* v = std::getenv("NA")) fo.accel_noise_density = std::atof(v);
      if (const char* v = std::getenv("ITER")) fo.max_iterations = std::atoi(v);
      if (const char* v = std::getenv("KDT")) fo.keyframe_dt = std::atof(v);
      if (std::getenv("PERANCHOR")) fo.bias = BiasModel::kPerAnchor;
      if (std::getenv("NOBIAS")) fo.bias = BiasModel::kNone;
      const FlightOutput out = RunFlightCalibration(log, fo);
      const Accuracy acc = Evaluate(syn, out);
      std::printf("traj %d seed %u: anchors mean %.1f max %.1f cm, trajectory rms %.1f cm, sigma %.3f, %.2f s\n", traj,
                  seed, 100 * acc.anchor_mean, 100 * acc.anchor_max, 100 * acc.trajectory_rms,
                  out.diagnostics.after.robust_sigma, out.diagnostics.solve_seconds);
      if (std::getenv("SUMMARY")) std::printf("  %s\n", out.diagnostics.solver_summary.c_str());
    }
  }
}

TEST(FlightAccuracyExperiment, Real) {
  if (std::getenv("REAL") == nullptr) GTEST_SKIP();
  const std::string dir = std::string(QUADSMC_SHARED_DIR) + "/data/uwb-inrol/filtering2";
  io::FlightLog log = io::ReadFlightLog(dir);
  log.truth.reset();
  const auto surveyed = io::ReadAnchorsYaml(dir + "/anchors_surveyed.yaml");
  FlightOptions fo;
  if (const char* v = std::getenv("NG")) fo.gyro_noise_density = std::atof(v);
  if (const char* v = std::getenv("NA")) fo.accel_noise_density = std::atof(v);
  if (std::getenv("TAG")) fo.estimate_tag_offset = true;
  if (std::getenv("NOBIAS")) fo.bias = BiasModel::kNone;
  const FlightOutput out = RunFlightCalibration(log, fo);
  std::vector<Eigen::Vector3d> est, sur;
  for (std::size_t a = 0; a < surveyed.size(); ++a) {
    est.push_back(out.result.anchors[a].p_WA);
    sur.push_back(surveyed[a].p_WA);
  }
  const Yaw4Dof g = AlignYawTranslation(est, sur);
  double raw = 0, rawmax = 0, al = 0, almax = 0;
  int in1 = 0, in2 = 0;
  for (std::size_t a = 0; a < est.size(); ++a) {
    const double e0 = (est[a] - sur[a]).norm(), e1 = (g.Apply(est[a]) - sur[a]).norm();
    raw += e0 / est.size();
    al += e1 / est.size();
    rawmax = std::max(rawmax, e0);
    almax = std::max(almax, e1);
    for (int k = 0; k < 3; ++k) {
      const double z = std::abs((g.Apply(est[a]) - sur[a])[k]) / out.result.anchors[a].position_sigma[k];
      in1 += z <= 1.0;
      in2 += z <= 2.0;
    }
    std::printf("anchor %d tau %.1f: err %.1f cm sigma %.1f %.1f %.1f cm\n", surveyed[a].id,
                out.diagnostics.autocorrelation_time[a], 100 * e0, 100 * out.result.anchors[a].position_sigma.x(),
                100 * out.result.anchors[a].position_sigma.y(), 100 * out.result.anchors[a].position_sigma.z());
  }
  std::printf("real: raw %.1f/%.1f cm, aligned %.1f/%.1f cm, sigma %.3f, n_g %.2e n_a %.2e, %.1f s\n%s\n", 100 * raw,
              100 * rawmax, 100 * al, 100 * almax, out.diagnostics.after.robust_sigma,
              out.diagnostics.gyro_noise_density, out.diagnostics.accel_noise_density, out.diagnostics.solve_seconds,
              out.diagnostics.solver_summary.c_str());
  std::printf("coverage (aligned, per axis): %d/24 within 1 sigma, %d/24 within 2\n", in1, in2);
}

}  // namespace
}  // namespace quadsmc::calibration
