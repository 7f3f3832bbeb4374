// Flight self-calibration accuracy on simulated flights with known truth,
// after the 4-DoF alignment (yaw and translation) that the data cannot fix.
#include <cmath>
#include <cstdio>
#include <cstdlib>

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
  for (int traj = 0; traj < 3; ++traj) {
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
      const FlightOutput out = RunFlightCalibration(log, fo);
      const Accuracy acc = Evaluate(syn, out);
      std::printf("traj %d seed %u: anchors mean %.1f max %.1f cm, trajectory rms %.1f cm, sigma %.3f, %.2f s\n", traj,
                  seed, 100 * acc.anchor_mean, 100 * acc.anchor_max, 100 * acc.trajectory_rms,
                  out.diagnostics.after.robust_sigma, out.diagnostics.solve_seconds);
    }
  }
}

}  // namespace
}  // namespace quadsmc::calibration
