#include "quadsmc/calibration/synthetic_log.h"

#include <cmath>
#include <random>

#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {
namespace {

struct Pose {
  Eigen::Vector3d p_WB;
  Eigen::Matrix3d R_WB;
};

// The tag trajectory, analytic so that derivatives are exact up to the
// finite-difference step.
Pose TrajectoryAt(double t) {
  Pose x;
  x.p_WB = Eigen::Vector3d(1.5 * std::sin(0.31 * t), 1.5 * std::sin(0.47 * t + 1.0), 1.5 + 0.6 * std::sin(0.23 * t));
  const double yaw = 0.35 * t;
  const double pitch = 0.3 * std::sin(0.9 * t);
  const double roll = 0.3 * std::sin(1.1 * t + 0.5);
  x.R_WB = RotZ(yaw) * RotY(pitch) * RotX(roll);
  return x;
}

}  // namespace

SyntheticSurveyLog MakeSurveyLog(const SyntheticSurveyOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unif(-1.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::exponential_distribution<double> nlos(1.0 / o.nlos_mean);

  SyntheticSurveyLog out;
  io::FlightLog& log = out.log;
  SyntheticSurveyTruth& tr = out.truth;
  log.meta.gravity = o.gravity;
  log.meta.tag_offset_B = o.tag_offset_B - o.tag_offset_error_B;
  tr.tag_offset_B = o.tag_offset_B;
  tr.range_scale = o.range_scale;

  // Anchors: box corners, then edge midpoints.
  const Eigen::Vector3d& lo = o.anchor_box_min;
  const Eigen::Vector3d& hi = o.anchor_box_max;
  std::vector<Eigen::Vector3d> sites;
  for (int k = 0; k < 8; ++k) {
    sites.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  }
  for (int k = 0; k < 4; ++k) sites.emplace_back(0.0, (k & 1) ? hi.y() : lo.y(), (k & 2) ? hi.z() : lo.z());
  for (int a = 0; a < o.n_anchors; ++a) {
    Eigen::Vector3d p = sites[a % sites.size()];
    if (o.coplanar_anchors) p.z() = hi.z();
    if (o.collinear_anchors) p = Eigen::Vector3d(lo.x() + (hi.x() - lo.x()) * a / std::max(1, o.n_anchors - 1), lo.y(), hi.z());
    tr.p_WA.push_back(p);
    tr.bias.push_back(o.bias_sigma * gauss(rng));
    io::AnchorPrior prior;
    prior.id = 10 + a;  // ids need not start at 0
    prior.p_WA = p + o.prior_error * Eigen::Vector3d(unif(rng), unif(rng), unif(rng));
    prior.sigma = o.prior_sigma;
    log.anchors.push_back(prior);
  }

  // Truth with periodic dropouts.
  const auto in_gap = [&](double t) {
    if (o.truth_gap_period <= 0.0) return false;
    const double phase = std::fmod(t, o.truth_gap_period);
    return phase > 0.5 * o.truth_gap_period && phase < 0.5 * o.truth_gap_period + o.truth_gap_length;
  };
  log.truth.emplace();
  const int n_truth = static_cast<int>(o.duration * o.truth_rate_hz);
  for (int i = 0; i <= n_truth; ++i) {
    const double t = i / o.truth_rate_hz;
    if (in_gap(t)) continue;
    const Pose x = TrajectoryAt(t);
    log.truth->push_back({t, x.p_WB, Eigen::Quaterniond(x.R_WB)});
  }

  // Ranges, round robin over anchors; some share a time stamp in pairs.
  const int n_uwb = static_cast<int>(o.duration * o.uwb_rate_hz);
  for (int i = 0; i < n_uwb; ++i) {
    const double t = (i / 2) * 2.0 / o.uwb_rate_hz;
    const int a = i % o.n_anchors;
    const Pose x = TrajectoryAt(t);
    const Eigen::Vector3d p_WT = x.p_WB + x.R_WB * o.tag_offset_B;
    double rho = (1.0 + o.range_scale) * (tr.p_WA[a] - p_WT).norm() + tr.bias[a] + o.range_sigma * gauss(rng);
    if (unit(rng) < o.nlos_probability) {
      rho += nlos(rng);
      ++tr.n_nlos;
    }
    log.uwb.push_back({t, log.anchors[a].id, std::max(rho, 0.0), 0});
  }

  // IMU from finite differences of the analytic trajectory.
  if (o.imu_rate_hz > 0.0) {
    const double h = 1e-3;
    const int n_imu = static_cast<int>(o.duration * o.imu_rate_hz);
    for (int i = 0; i <= n_imu; ++i) {
      const double t = i / o.imu_rate_hz;
      const Pose xm = TrajectoryAt(t - h), x0 = TrajectoryAt(t), xp = TrajectoryAt(t + h);
      const Eigen::Vector3d a_W = (xp.p_WB - 2.0 * x0.p_WB + xm.p_WB) / (h * h);
      const Eigen::Vector3d w_B = LogSO3(xm.R_WB.transpose() * xp.R_WB) / (2.0 * h);
      io::ImuSample s;
      s.t = t;
      s.w_m_B = w_B + o.gyro_bias + o.gyro_noise * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      s.a_m_B = x0.R_WB.transpose() * (a_W + o.gravity * Eigen::Vector3d::UnitZ()) + o.accel_bias +
                o.accel_noise * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      log.imu.push_back(s);
    }
  }
  return out;
}

io::FlightLog MakeStaticImuLog(const SyntheticStaticImuOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  io::FlightLog log;
  log.meta.gravity = o.gravity;
  const Eigen::Matrix3d Ma_inv = o.accel_matrix.inverse();
  const Eigen::Matrix3d Mg_inv = o.gyro_matrix.inverse();
  const double dt = 1.0 / o.rate_hz;
  double t = 0.0;
  const auto emit = [&](const Eigen::Matrix3d& R_WB, const Eigen::Vector3d& w_B) {
    io::ImuSample s;
    s.t = t;
    const Eigen::Vector3d f_B = R_WB.transpose() * (o.gravity * Eigen::Vector3d::UnitZ());
    s.a_m_B = Ma_inv * f_B + o.accel_bias + o.accel_noise * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    s.w_m_B = Mg_inv * w_B + o.gyro_bias + o.gyro_noise * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    log.imu.push_back(s);
    t += dt;
  };
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const int n_init = static_cast<int>(o.initial_static * o.rate_hz);
  for (int i = 0; i < n_init; ++i) emit(R, Eigen::Vector3d::Zero());
  for (int k = 0; k < o.n_poses; ++k) {
    // Uniformly random next orientation, then the single-axis turn to it:
    // R(tau) = R_k Exp(s(tau) phi), s = (1 - cos(pi tau)) / 2, so w_B = s' phi.
    const Eigen::Matrix3d R_next =
        Eigen::Quaterniond(Eigen::Vector4d(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized())
            .toRotationMatrix();
    const Eigen::Vector3d phi = LogSO3(R.transpose() * R_next);
    const int n_move = static_cast<int>(o.motion_duration * o.rate_hz);
    for (int i = 0; i < n_move; ++i) {
      const double tau = static_cast<double>(i) / n_move;
      const double s = 0.5 * (1.0 - std::cos(M_PI * tau));
      const double s_dot = 0.5 * M_PI * std::sin(M_PI * tau) / o.motion_duration;
      emit(R * ExpSO3(Eigen::Vector3d(s * phi)), s_dot * phi);
    }
    R = R * ExpSO3(phi);
    const int n_static = static_cast<int>(o.static_duration * o.rate_hz);
    for (int i = 0; i < n_static; ++i) emit(R, Eigen::Vector3d::Zero());
  }
  return log;
}

}  // namespace quadsmc::calibration
