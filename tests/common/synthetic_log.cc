#include "tests/common/synthetic_log.h"

#include <cmath>

#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {
namespace {

struct Pose {
  Eigen::Vector3d p_WB;
  Eigen::Matrix3d R_WB;
};

// The tag trajectory, analytic so that derivatives are exact up to the
// finite-difference step. Variant 0: a slow Lissajous with the yaw turning;
// 1: a faster figure-eight with yaw swinging back and forth; 2: a square-ish
// orbit at two heights with larger tilts.
Pose TrajectoryAt(int variant, double t) {
  Pose x;
  double yaw = 0.0, pitch = 0.0, roll = 0.0;
  switch (variant) {
    case 1:
      x.p_WB = Eigen::Vector3d(1.4 * std::sin(0.5 * t), 1.2 * std::sin(1.0 * t), 1.4 + 0.4 * std::sin(0.37 * t + 0.5));
      yaw = 1.2 * std::sin(0.21 * t);
      pitch = 0.25 * std::sin(1.3 * t + 0.2);
      roll = 0.35 * std::sin(0.8 * t);
      break;
    case 2:
      x.p_WB = Eigen::Vector3d(1.3 * std::cos(0.4 * t) + 0.3 * std::cos(1.2 * t),
                               1.3 * std::sin(0.4 * t) - 0.3 * std::sin(1.2 * t),
                               1.5 + 0.5 * std::tanh(3.0 * std::sin(0.15 * t)));
      yaw = -0.25 * t + 0.5 * std::sin(0.6 * t);
      pitch = 0.4 * std::sin(0.7 * t + 1.0);
      roll = 0.4 * std::sin(0.9 * t);
      break;
    default:
      x.p_WB =
          Eigen::Vector3d(1.5 * std::sin(0.31 * t), 1.5 * std::sin(0.47 * t + 1.0), 1.5 + 0.6 * std::sin(0.23 * t));
      yaw = 0.35 * t;
      pitch = 0.3 * std::sin(0.9 * t);
      roll = 0.3 * std::sin(1.1 * t + 0.5);
      break;
  }
  x.R_WB = RotZ(yaw) * RotY(pitch) * RotX(roll);
  return x;
}

// N(0, 1) and vector draws from the project's portable generator (the
// standard distributions differ between standard libraries).
Eigen::Vector3d Normal3(estimation::Rng& rng) {
  const double x = rng.Normal(), y = rng.Normal(), z = rng.Normal();
  return {x, y, z};
}
double UniformSym(estimation::Rng& rng) { return 2.0 * rng.Uniform() - 1.0; }
double Exponential(estimation::Rng& rng, double mean) { return -mean * std::log(rng.UniformOpen0()); }

}  // namespace

SyntheticSurveyLog MakeSurveyLog(const SyntheticSurveyOptions& o) {
  estimation::Rng rng(o.seed);

  SyntheticSurveyLog out;
  io::FlightLog& log = out.log;
  SyntheticSurveyTruth& tr = out.truth;
  log.meta.gravity_mps2 = o.gravity_mps2;
  log.meta.tag_offset_B_m = o.tag_offset_B - o.tag_offset_error_B;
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
    if (o.collinear_anchors)
      p = Eigen::Vector3d(lo.x() + (hi.x() - lo.x()) * a / std::max(1, o.n_anchors - 1), lo.y(), hi.z());
    tr.p_WA.push_back(p);
    tr.bias.push_back(o.bias_sigma * rng.Normal());
    io::AnchorPrior prior;
    prior.id = 10 + a;  // ids need not start at 0
    const double ex = UniformSym(rng), ey = UniformSym(rng), ez = UniformSym(rng);
    prior.p_WA = p + o.prior_error * Eigen::Vector3d(ex, ey, ez);
    prior.sigma_m = o.prior_sigma;
    log.anchors.push_back(prior);
  }

  if (o.anchor_anisotropy_sigma > 0.0) {
    for (int a = 0; a < o.n_anchors; ++a) {
      AnisotropyCoefficients c;
      for (int k = 0; k < kAnisotropyTerms; ++k) c[k] = o.anchor_anisotropy_sigma * rng.Normal();
      tr.anisotropy_anchor.push_back(c);
    }
  }
  if (o.anisotropy_sigma > 0.0) {
    for (int k = 0; k < kTagAnisotropyTerms; ++k) tr.anisotropy_tag[k] = o.anisotropy_sigma * rng.Normal();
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
    const Pose x = TrajectoryAt(o.trajectory, t);
    log.truth->push_back({t, x.p_WB, Eigen::Quaterniond(x.R_WB)});
  }

  // Ranges, round robin over anchors; some share a time stamp in pairs.
  const int n_uwb = static_cast<int>(o.duration * o.uwb_rate_hz);
  for (int i = 0; i < n_uwb; ++i) {
    const double t = (i / 2) * 2.0 / o.uwb_rate_hz;
    const int a = i % o.n_anchors;
    const Pose x = TrajectoryAt(o.trajectory, t);
    const Eigen::Vector3d p_WT = x.p_WB + x.R_WB * o.tag_offset_B;
    const Eigen::Vector3d d_W = p_WT - tr.p_WA[a];
    const double sigma_m = o.range_sigma_per_anchor_m.empty()
                               ? o.range_sigma_m
                               : o.range_sigma_per_anchor_m[a % o.range_sigma_per_anchor_m.size()];
    double rho = (1.0 + o.range_scale) * d_W.norm() + tr.bias[a] + sigma_m * rng.Normal();
    if (o.anisotropy_sigma > 0.0 || o.anchor_anisotropy_sigma > 0.0) {
      const AnisotropyCoefficients c_A =
          tr.anisotropy_anchor.empty() ? AnisotropyCoefficients::Zero() : tr.anisotropy_anchor[a];
      rho += AnisotropyBias<double>(d_W, d_W.norm(), x.R_WB, AnisotropyProjection::Zero(), TagHarmonicMean::Zero(), c_A,
                                    tr.anisotropy_tag);
    }
    if (rng.Bernoulli(o.nlos_probability)) {
      rho += Exponential(rng, o.nlos_mean);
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
      const Pose xm = TrajectoryAt(o.trajectory, t - h), x0 = TrajectoryAt(o.trajectory, t),
                 xp = TrajectoryAt(o.trajectory, t + h);
      const Eigen::Vector3d a_W = (xp.p_WB - 2.0 * x0.p_WB + xm.p_WB) / (h * h);
      const Eigen::Vector3d w_B = LogSO3(xm.R_WB.transpose() * xp.R_WB) / (2.0 * h);
      io::ImuSample s;
      s.t_s = t;
      s.w_m_B = w_B + o.gyro_bias_radps + o.gyro_noise_radps * Normal3(rng);
      s.a_m_B = x0.R_WB.transpose() * (a_W + o.gravity_mps2 * Eigen::Vector3d::UnitZ()) + o.accel_bias_mps2 +
                o.accel_noise_mps2 * Normal3(rng);
      log.imu.push_back(s);
    }
  }
  return out;
}

io::FlightLog MakeStaticImuLog(const SyntheticStaticImuOptions& o) {
  estimation::Rng rng(o.seed);
  io::FlightLog log;
  log.meta.gravity_mps2 = o.gravity_mps2;
  const Eigen::Matrix3d Ma_inv = o.accel_matrix.inverse();
  const Eigen::Matrix3d Mg_inv = o.gyro_matrix.inverse();
  const double dt = 1.0 / o.rate_hz;
  double t = 0.0;
  const auto emit = [&](const Eigen::Matrix3d& R_WB, const Eigen::Vector3d& w_B) {
    io::ImuSample s;
    s.t_s = t;
    const Eigen::Vector3d f_B = R_WB.transpose() * (o.gravity_mps2 * Eigen::Vector3d::UnitZ());
    s.a_m_B = Ma_inv * f_B + o.accel_bias_mps2 + o.accel_noise_mps2 * Normal3(rng);
    s.w_m_B = Mg_inv * w_B + o.gyro_bias_radps + o.gyro_noise_radps * Normal3(rng);
    log.imu.push_back(s);
    t += dt;
  };
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const int n_init = static_cast<int>(o.initial_static * o.rate_hz);
  for (int i = 0; i < n_init; ++i) emit(R, Eigen::Vector3d::Zero());
  for (int k = 0; k < o.n_poses; ++k) {
    // Uniformly random next orientation, then the single-axis turn to it:
    // R(tau) = R_k Exp(s(tau) phi), s = (1 - cos(pi tau)) / 2, so w_B = s' phi.
    Eigen::Vector4d q;
    for (int i = 0; i < 4; ++i) q[i] = rng.Normal();  // in sequence: argument order is unspecified
    const Eigen::Matrix3d R_next = Eigen::Quaterniond(q.normalized()).toRotationMatrix();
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
