#include "quadsmc/calibration/vehicle_identification.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <ceres/loss_function.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "quadsmc/calibration/jacobian_covariance.h"
#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/calibration/truth_interpolation.h"
#include "quadsmc/calibration/vehicle_identification_residuals.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_writer.h"

namespace quadsmc::calibration {
namespace {

// [s] the motor lag's linearisation point moves in steps above this (and the
// first-order form is used below it: its error, O(tau^2 d2T/dt2), is then far
// below the sigma of any flight); the exact lag is computed up to kMaxTauS.
constexpr double kTauStepS = 1e-4;
constexpr double kMaxTauS = 0.5;

// Zero-order-hold motor commands: exact integrals and local means.
class HeldCommands {
 public:
  explicit HeldCommands(const std::vector<io::MotorCommand>& c) : c_(c), cum_(c.size() + 1, Eigen::Vector4d::Zero()) {
    for (std::size_t k = 0; k + 1 < c.size(); ++k) cum_[k + 1] = cum_[k] + c[k].thrust_N * (c[k + 1].t - c[k].t);
    std::vector<double> dt;
    for (std::size_t k = 0; k + 1 < c.size(); ++k) dt.push_back(c[k + 1].t - c[k].t);
    period_ = dt.empty() ? 0.0 : Median(dt);
  }

  double start() const { return c_.front().t; }
  // The last command is held for one median period, not indefinitely.
  double end() const { return c_.back().t + period_; }
  double period() const { return period_; }

  /// Integral of the held commands from start() to t (start() <= t <= end()).
  Eigen::Vector4d Cumulative(double t) const {
    const auto it =
        std::upper_bound(c_.begin(), c_.end(), t, [](double x, const io::MotorCommand& m) { return x < m.t; });
    const std::size_t k = static_cast<std::size_t>(it - c_.begin()) - 1;
    return cum_[k] + c_[k].thrust_N * (t - c_[k].t);
  }

  /// Mean over [a, b].
  Eigen::Vector4d Mean(double a, double b) const { return (Cumulative(b) - Cumulative(a)) / (b - a); }

  bool Covers(double a, double b) const { return a >= start() && b <= end(); }

 private:
  const std::vector<io::MotorCommand>& c_;
  std::vector<Eigen::Vector4d> cum_;
  double period_{0.0};
};

// The thrusts a first-order motor lag tau dT_app/dt = T_cmd - T_app makes of
// the held commands, as held values again: each entry is the exact mean of the
// lagged thrust over its hold interval (the ZOH solution T_app(t_k + s) =
// T_k + (T_app(t_k) - T_k) exp(-s / tau)), starting settled on the first command
// as the plant does. Integrals over whole hold intervals are exact.
std::vector<io::MotorCommand> LaggedCommands(const std::vector<io::MotorCommand>& c, double period, double tau) {
  std::vector<io::MotorCommand> out = c;
  Eigen::Vector4d x = c.front().thrust_N;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double dt = k + 1 < c.size() ? c[k + 1].t - c[k].t : period;
    const Eigen::Vector4d& target = c[k].thrust_N;
    if (dt <= 0.0) continue;
    const double a = std::exp(-dt / tau);
    out[k].thrust_N = target + (x - target) * (tau * (1.0 - a) / dt);
    x = target + (x - target) * a;
  }
  return out;
}

struct ForceWindow {
  double t0{}, t1{};  // [s] the window's IMU sample times
  Eigen::Vector3d a_mean;
  Eigen::Vector3d v_mean;  // [m/s] mean velocity in the drag's frame (B or W)
  double u_mean{}, u_rate{};
  Eigen::Matrix3d A;
};

struct MomentWindow {
  double m0{}, m1{};  // [s] the middles of the end gyro samples' intervals
  Eigen::Vector3d dw_rate, w_mean;
  Eigen::Matrix3d P;
  Eigen::Vector4d T_mean{Eigen::Vector4d::Zero()}, T_rate{Eigen::Vector4d::Zero()};
};

// Parameter blocks, each a plain array the problem points into.
struct Params {
  double a_T[1]{};
  double d[3]{};
  double b_a[3]{};
  double j_diag[3]{};
  double j_prod[3]{};
  double k_q[1]{};
  double com[2]{};
  double tau[1]{};
  double b_g[3]{};
};

struct Prior {
  double* block;
  int size;
  std::vector<double> mean, sigma;
};

// Per-axis white-noise sigma of the pose positions [m] from 4th differences,
// where the motion itself (snap dt^4) is negligible: var(d4 p) = 70 sigma^2.
Eigen::Vector3d PositionNoiseSigma(const std::vector<io::TruthPose>& truth) {
  Eigen::Vector3d out;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> d4;
    for (std::size_t k = 2; k + 2 < truth.size(); ++k) {
      d4.push_back(truth[k - 2].p_WB[c] - 4 * truth[k - 1].p_WB[c] + 6 * truth[k].p_WB[c] - 4 * truth[k + 1].p_WB[c] +
                   truth[k + 2].p_WB[c]);
    }
    const ResidualStats st = Summarise(d4);
    out[c] = st.robust_sigma / std::sqrt(70.0);
  }
  return out;
}

std::string Status(double ratio, const VehicleIdOptions& o) {
  if (!(ratio < o.at_prior_ratio)) return "at prior";
  return ratio < o.excited_ratio ? "excited" : "weak";
}

std::string Fmt(double v, int sig = 4) {
  std::ostringstream s;
  s << std::setprecision(sig) << v;
  return s.str();
}

}  // namespace

const IdentifiedParameter* VehicleIdentification::Find(const std::string& name) const {
  for (const auto& p : parameters) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

VehicleIdentification RunVehicleIdentification(const io::FlightLog& log, const VehicleIdOptions& o) {
  const std::string dir = log.folder.empty() ? "<log>" : log.folder;
  if (!log.motors || log.motors->size() < 2) {
    throw io::InputError(dir + "/motors.csv", 0, "", "missing: vehicle identification needs the motor commands");
  }
  if (log.imu.size() < 2)
    throw io::InputError(dir + "/imu.csv", 0, "", "missing: vehicle identification needs the IMU");
  if (!log.truth || log.truth->size() < 4) {
    throw io::InputError(dir + "/truth.csv", 0, "",
                         "missing: vehicle identification needs a pose source (motion capture in truth.csv)");
  }
  if (!log.meta.arm_length_m || !log.meta.yaw_moment_per_thrust_m) {
    throw io::InputError(dir + "/log.yaml", 0, "arm_length_m", "required with motors.csv");
  }
  const double l = *log.meta.arm_length_m;
  const double k_q0 = *log.meta.yaw_moment_per_thrust_m;
  const double g = log.meta.gravity;
  const HeldCommands cmd(*log.motors);
  const TruthInterpolator pose(*log.truth, o.max_pose_gap_s);

  std::vector<double> imu_dt, pose_dt;
  for (std::size_t k = 0; k + 1 < log.imu.size(); ++k) imu_dt.push_back(log.imu[k + 1].t - log.imu[k].t);
  for (std::size_t k = 0; k + 1 < log.truth->size(); ++k) pose_dt.push_back((*log.truth)[k + 1].t - (*log.truth)[k].t);
  const double dt_imu = Median(imu_dt);
  const double dt_pose = Median(pose_dt);
  if (!(dt_imu > 0.0)) throw io::InputError(dir + "/imu.csv", 0, "t", "samples have no time spacing");
  // Velocity by central difference over +-2 pose periods: the noise of a
  // motion-capture position (~1 mm) divided by 2h stays well below the speeds
  // that excite the drag, and the truncation error h^2 jerk / 6 is sub-mm/s.
  const double h = 2.0 * dt_pose;
  const int n = std::max(2, static_cast<int>(std::lround(o.window_s / dt_imu)));
  const auto velocity = [&](double t) -> std::optional<Eigen::Vector3d> {
    const auto a = pose.At(t - h), b = pose.At(t + h);
    if (!a || !b) return std::nullopt;
    return Eigen::Vector3d((b->p_WB - a->p_WB) / (2.0 * h));
  };

  // ---- windows ----
  std::vector<ForceWindow> fw;
  std::vector<MomentWindow> mw;
  int dropped = 0;
  const auto& imu = log.imu;
  const double smooth = std::max(0.5 * o.window_s, cmd.period());  // half-width of the end-point command means
  for (std::size_t i = 0; i + n + 1 < imu.size(); i += n) {
    const std::size_t j = i + n;
    bool ok = true;
    for (std::size_t k = i; k <= j; ++k) ok = ok && (imu[k + 1].t - imu[k].t) < 3.0 * dt_imu;
    const double t0 = imu[i].t, t1 = imu[j].t;
    const double m0 = 0.5 * (imu[i].t + imu[i + 1].t), m1 = 0.5 * (imu[j].t + imu[j + 1].t);
    ok = ok && cmd.Covers(t0 - smooth, m1 + smooth);
    ForceWindow f;
    f.a_mean.setZero();
    f.v_mean.setZero();
    f.A.setZero();
    for (std::size_t k = i; ok && k < j; ++k) {
      const auto p = pose.At(imu[k].t);
      const auto v = velocity(0.5 * (imu[k].t + imu[k + 1].t));
      if (!p || !v) {
        ok = false;
        break;
      }
      f.a_mean += imu[k].a_m_B / n;
      if (o.drag_in_body_frame) {
        // Rotor drag: the specific force in B is -D v_B / m, v_B = R_WB^T v_WB_W.
        const Eigen::Vector3d v_B = p->R_WB.transpose() * *v;
        f.A += Eigen::Matrix3d(v_B.asDiagonal()) / n;
        f.v_mean += v_B / n;
      } else {
        // Eq. (3): the world-frame -K v_WB_W / m seen in B.
        f.A += p->R_WB.transpose() * v->asDiagonal() / n;
        f.v_mean += *v / n;
      }
    }
    if (!ok) {
      ++dropped;
      continue;
    }
    f.t0 = t0;
    f.t1 = t1;
    fw.push_back(f);

    // Gyro samples are rates averaged over their interval: placed at its middle.
    MomentWindow m;
    m.dw_rate = (imu[j].w_m_B - imu[i].w_m_B) / (m1 - m0);
    m.P.setZero();
    m.w_mean.setZero();
    double wsum = 0.0;
    for (std::size_t k = i; k <= j; ++k) {
      const double mk_prev = k == i ? m0 : 0.5 * (imu[k - 1].t + imu[k].t);
      const double mk = 0.5 * (imu[k].t + imu[k + 1].t);
      const double mk_next = k == j ? m1 : 0.5 * (imu[k + 1].t + imu[k + 2].t);
      const double wk = 0.5 * ((k == i ? 0.0 : mk - mk_prev) + (k == j ? 0.0 : mk_next - mk));  // trapezoid
      m.P += wk * imu[k].w_m_B * imu[k].w_m_B.transpose();
      m.w_mean += wk * imu[k].w_m_B;
      wsum += wk;
    }
    m.P /= wsum;
    m.w_mean /= wsum;
    m.m0 = m0;
    m.m1 = m1;
    mw.push_back(m);
  }

  // The commands' part of each window, linear in tau around tau0. At tau0 = 0:
  // the first-order form of the lag, int T_app = int T - tau (T_app(end) -
  // T_app(start)), with the end values taken as means of the commands over
  // +-smooth. Otherwise the window means of the exactly lagged commands and
  // their derivative in tau (central difference), T_app(tau) ~ T_app(tau0) +
  // (tau - tau0) dT_app/dtau, written in the residuals' form mean - tau rate:
  // relinearised as tau moves, this is Gauss-Newton on the exact lag.
  const auto linearise = [&](double tau0) {
    if (tau0 <= 0.0) {
      for (auto& f : fw) {
        f.u_mean = cmd.Mean(f.t0, f.t1).sum();
        f.u_rate = (cmd.Mean(f.t1 - smooth, f.t1 + smooth).sum() - cmd.Mean(f.t0 - smooth, f.t0 + smooth).sum()) /
                   (f.t1 - f.t0);
      }
      for (auto& m : mw) {
        m.T_mean = cmd.Mean(m.m0, m.m1);
        m.T_rate = (cmd.Mean(m.m1 - smooth, m.m1 + smooth) - cmd.Mean(m.m0 - smooth, m.m0 + smooth)) / (m.m1 - m.m0);
      }
      return;
    }
    const double dtau = 0.5 * std::min(tau0, kTauStepS);
    const std::vector<io::MotorCommand> c0 = LaggedCommands(*log.motors, cmd.period(), tau0);
    const std::vector<io::MotorCommand> cp = LaggedCommands(*log.motors, cmd.period(), tau0 + dtau);
    const std::vector<io::MotorCommand> cm = LaggedCommands(*log.motors, cmd.period(), tau0 - dtau);
    const HeldCommands h0(c0), hp(cp), hm(cm);
    for (auto& f : fw) {
      const double slope = (hp.Mean(f.t0, f.t1).sum() - hm.Mean(f.t0, f.t1).sum()) / (2.0 * dtau);
      f.u_mean = h0.Mean(f.t0, f.t1).sum() - tau0 * slope;
      f.u_rate = -slope;
    }
    for (auto& m : mw) {
      const Eigen::Vector4d slope = (hp.Mean(m.m0, m.m1) - hm.Mean(m.m0, m.m1)) / (2.0 * dtau);
      m.T_mean = h0.Mean(m.m0, m.m1) - tau0 * slope;
      m.T_rate = -slope;
    }
  };
  linearise(0.0);

  if (fw.size() < 50) {
    throw io::InputError(dir + "/motors.csv", 0, "",
                         "motors.csv, imu.csv and truth.csv overlap in " + std::to_string(fw.size()) + " windows of " +
                             Fmt(o.window_s) + " s (at least 50 needed)");
  }

  // ---- priors and initial values ----
  std::vector<double> u_means;
  u_means.reserve(fw.size());
  for (const auto& f : fw) u_means.push_back(f.u_mean);
  const double a_T0 = g / Median(u_means);  // hover: a_T sum T = g
  const double m0 = 1.0 / a_T0;
  const Eigen::Vector3d J0 = m0 * l * l * Eigen::Vector3d(0.5, 0.5, 1.0);
  Params x;
  x.a_T[0] = a_T0;
  for (int i = 0; i < 3; ++i) x.j_diag[i] = J0[i];
  x.k_q[0] = k_q0;
  std::vector<Prior> priors{
      {x.a_T, 1, {a_T0}, {o.thrust_gain_prior_rel_sigma * a_T0}},
      {x.d, 3, {0, 0, 0}, std::vector<double>(3, o.drag_prior_sigma_per_s)},
      {x.b_a, 3, {0, 0, 0}, std::vector<double>(3, o.accel_bias_prior_sigma_mps2)},
      {x.j_diag,
       3,
       {J0[0], J0[1], J0[2]},
       {o.inertia_prior_rel_sigma * J0[0], o.inertia_prior_rel_sigma * J0[1], o.inertia_prior_rel_sigma * J0[2]}},
      {x.j_prod, 3, {0, 0, 0}, std::vector<double>(3, o.product_prior_rel_sigma * J0.mean())},
      {x.k_q, 1, {k_q0}, {o.yaw_moment_prior_rel_sigma * k_q0}},
      {x.com, 2, {0, 0}, std::vector<double>(2, o.com_prior_sigma_m)},
      {x.tau, 1, {0}, {o.motor_time_constant_prior_sigma_s}},
      {x.b_g, 3, {0, 0, 0}, std::vector<double>(3, o.gyro_bias_prior_sigma_radps)},
  };
  const auto held = [&](const double* b) {
    return (b == x.j_prod && !o.estimate_products) || (b == x.com && !o.estimate_com_offset) ||
           (b == x.tau && !o.estimate_motor_time_constant);
  };

  // ---- solve: sigmas re-estimated from the residuals between passes ----
  Eigen::Vector3d sig_f = Eigen::Vector3d::Constant(0.1);  // [m/s^2] first guess
  Eigen::Vector3d sig_m = Eigen::Vector3d::Constant(1.0);  // [rad/s^2] first guess
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> force_ids, moment_ids, prior_ids;
  ceres::Solver::Summary summary;
  // At least three passes (sigmas from the data, then Huber); more while the
  // lag's linearisation point moves.
  constexpr int kMinPasses = 3;
  constexpr int kMaxPasses = 8;
  double tau0 = 0.0;
  bool tau_converged = true;
  for (int pass = 0;; ++pass) {
    problem = std::make_unique<ceres::Problem>();
    force_ids.clear();
    moment_ids.clear();
    prior_ids.clear();
    // Huber at 3 sigma once the sigmas come from the data: a glitch in the
    // pose or a motor saturation the log does not show cannot dominate.
    const auto loss = [&]() -> ceres::LossFunction* { return pass == 0 ? nullptr : new ceres::HuberLoss(3.0); };
    for (const auto& f : fw) {
      force_ids.push_back(problem->AddResidualBlock(
          ForceWindowResidual::Create(f.a_mean, f.u_mean, f.u_rate, f.A, sig_f), loss(), x.a_T, x.d, x.b_a, x.tau));
    }
    for (const auto& m : mw) {
      moment_ids.push_back(problem->AddResidualBlock(
          MomentWindowResidual::Create(m.dw_rate, m.P, m.w_mean, m.T_mean, m.T_rate, l, sig_m), loss(), x.j_diag,
          x.j_prod, x.k_q, x.com, x.tau, x.b_g));
    }
    for (const auto& p : priors) {
      Eigen::MatrixXd A = Eigen::VectorXd::Map(p.sigma.data(), p.size).cwiseInverse().asDiagonal();
      const Eigen::VectorXd b = Eigen::VectorXd::Map(p.mean.data(), p.size);
      prior_ids.push_back(problem->AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, p.block));
      if (held(p.block)) problem->SetParameterBlockConstant(p.block);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = o.max_iterations;
    so.num_threads = o.num_threads;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    ceres::Solve(so, problem.get(), &summary);
    if (!summary.IsSolutionUsable()) throw std::runtime_error("vehicle identification: " + summary.message);
    // Below kTauStepS the first-order form is exact to well under its sigma.
    const double tau_new = o.estimate_motor_time_constant && x.tau[0] > kTauStepS ? std::min(x.tau[0], kMaxTauS) : 0.0;
    const bool relinearise = std::abs(tau_new - tau0) > kTauStepS;
    if (pass + 1 >= kMaxPasses) tau_converged = !relinearise;
    if (pass + 1 >= kMaxPasses || (pass + 1 >= kMinPasses && !relinearise)) break;
    if (relinearise) {
      tau0 = tau_new;
      linearise(tau0);
    }
    // Robust spread of each residual component, in physical units.
    for (int kind = 0; kind < 2; ++kind) {
      const auto& ids = kind == 0 ? force_ids : moment_ids;
      Eigen::Vector3d& sig = kind == 0 ? sig_f : sig_m;
      std::vector<std::vector<double>> e(3);
      for (auto id : ids) {
        double r[3];
        problem->EvaluateResidualBlock(id, false, nullptr, r, nullptr);
        for (int c = 0; c < 3; ++c) e[c].push_back(r[c] * sig[c]);
      }
      for (int c = 0; c < 3; ++c) sig[c] = std::max(Summarise(e[c]).robust_sigma, 1e-12);
    }
  }

  // ---- covariance: windows weighted by their residuals' autocorrelation ----
  std::vector<double*> blocks;
  for (const auto& p : priors) {
    if (!held(p.block)) blocks.push_back(p.block);
  }
  std::vector<ResidualGroup> groups;
  for (int kind = 0; kind < 2; ++kind) {
    const auto& ids = kind == 0 ? force_ids : moment_ids;
    double tau_max = 1.0;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> e;
      for (auto id : ids) {
        double r[3];
        problem->EvaluateResidualBlock(id, false, nullptr, r, nullptr);
        e.push_back(r[c]);
      }
      tau_max = std::max(tau_max, IntegratedAutocorrelationTime(e));
    }
    groups.push_back({ids, 1.0 / tau_max});
  }
  groups.push_back({prior_ids, 1.0});
  JacobianCovariance cov = ComputeJacobianCovariance(*problem, blocks, groups);
  // The drag's regressor is a velocity differentiated from noisy positions
  // (errors in variables, which the least-squares sigma ignores): the share of
  // the velocity variance that is noise, lambda = sigma_v^2 / var(v), dilutes
  // the estimate by that fraction of a value the prior bounds. In hover
  // lambda ~ 1 and the drag sigma returns to the prior's.
  const Eigen::Vector3d sigma_v = PositionNoiseSigma(*log.truth) * std::sqrt(2.0) / (2.0 * h);
  Eigen::Vector3d velocity_noise_share;
  {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    for (const auto& f : fw) mean += f.v_mean / static_cast<double>(fw.size());
    for (const auto& f : fw) sq += (f.v_mean - mean).cwiseAbs2() / static_cast<double>(fw.size());
    for (int c = 0; c < 3; ++c) {
      // A window mean of n samples of a +-h difference averages the noise over ~ (window + 2h) / (2h) lengths.
      const double noise_var = sigma_v[c] * sigma_v[c] * std::min(1.0, 2.0 * h / (o.window_s + 2.0 * h));
      velocity_noise_share[c] = std::min(1.0, noise_var / std::max(sq[c], 1e-300));
      if (cov.ok && !held(x.d)) {
        const int k = cov.offset.at(x.d) + c;
        const double extra = velocity_noise_share[c] * o.drag_prior_sigma_per_s;
        cov.C(k, k) += extra * extra;
      }
    }
  }

  // Joint covariance of two scalar entries (0 for held blocks).
  const auto C = [&](const double* b1, int k1, const double* b2, int k2) {
    const auto i1 = cov.offset.find(b1), i2 = cov.offset.find(b2);
    if (i1 == cov.offset.end() || i2 == cov.offset.end()) return 0.0;
    return cov.C(i1->second + k1, i2->second + k2);
  };
  const auto prior_sigma = [&](const double* b, int k) {
    for (const auto& p : priors) {
      if (p.block == b) return p.sigma[k];
    }
    return 0.0;
  };

  VehicleIdentification out;
  out.windows = static_cast<int>(fw.size());
  out.windows_dropped = dropped;
  out.force_residual_sigma_mps2 = sig_f;
  out.angular_residual_sigma_radps2 = sig_m;
  if (!cov.ok) out.warnings.push_back("the information matrix is rank deficient: sigmas are NaN");
  if (!tau_converged) {
    out.warnings.push_back("the motor time constant's linearisation had not settled after " +
                           std::to_string(kMaxPasses) + " passes");
  }

  // Raw parameter -> status (posterior / prior sigma).
  const auto add = [&](const std::string& name, double est, double sigma, double prior, double psig, const double* b,
                       int k) {
    IdentifiedParameter p{name, est, sigma, prior, psig, ""};
    p.status = held(b) ? "held" : Status(std::sqrt(C(b, k, b, k)) / prior_sigma(b, k), o);
    out.parameters.push_back(p);
  };
  const double aT = x.a_T[0];
  const bool mass_known = o.known_mass_kg > 0.0;
  // c: the commands' thrust gain (true thrust = c T_cmd); 1 unless the mass is given.
  const double c = mass_known ? aT * o.known_mass_kg : 1.0;
  const double mass = mass_known ? o.known_mass_kg : 1.0 / aT;
  const double s_aT = std::sqrt(C(x.a_T, 0, x.a_T, 0));
  const double ps_aT = prior_sigma(x.a_T, 0);
  add("thrust_gain_per_kg", aT, s_aT, a_T0, ps_aT, x.a_T, 0);
  if (mass_known) {
    add("thrust_gain", c, o.known_mass_kg * s_aT, a_T0 * o.known_mass_kg, o.known_mass_kg * ps_aT, x.a_T, 0);
  } else {
    add("mass_kg", mass, s_aT / (aT * aT), 1.0 / a_T0, ps_aT / (a_T0 * a_T0), x.a_T, 0);
  }
  const char* axes = "xyz";
  const std::string drag_name = o.drag_in_body_frame ? "rotor_drag_" : "drag_";
  for (int i = 0; i < 3; ++i) {
    // K_i = d_i m; with m = 1 / a_T: dK/dd = m, dK/da_T = -d m^2 (or 0 for a known mass).
    const double gd = mass, ga = mass_known ? 0.0 : -x.d[i] * mass * mass;
    const double var =
        gd * gd * C(x.d, i, x.d, i) + ga * ga * C(x.a_T, 0, x.a_T, 0) + 2 * gd * ga * C(x.d, i, x.a_T, 0);
    add(drag_name + axes[i] + "_Ns_per_m", x.d[i] * mass, std::sqrt(var), 0.0, mass * prior_sigma(x.d, i), x.d, i);
  }
  // J = c J~ (J~ in the units of the commands); dJ/dJ~ = c, dJ/da_T = m_known J~.
  const auto inertia = [&](const std::string& name, const double* b, int k, double prior) {
    const double gj = c, ga = mass_known ? o.known_mass_kg * b[k] : 0.0;
    const double var = gj * gj * C(b, k, b, k) + ga * ga * C(x.a_T, 0, x.a_T, 0) + 2 * gj * ga * C(b, k, x.a_T, 0);
    add(name, c * b[k], std::sqrt(var), c * prior, c * prior_sigma(b, k), b, k);
  };
  inertia("inertia_xx_kgm2", x.j_diag, 0, J0[0]);
  inertia("inertia_yy_kgm2", x.j_diag, 1, J0[1]);
  inertia("inertia_zz_kgm2", x.j_diag, 2, J0[2]);
  inertia("inertia_xy_kgm2", x.j_prod, 0, 0.0);
  inertia("inertia_xz_kgm2", x.j_prod, 1, 0.0);
  inertia("inertia_yz_kgm2", x.j_prod, 2, 0.0);
  add("yaw_moment_per_thrust_m", x.k_q[0], std::sqrt(C(x.k_q, 0, x.k_q, 0)), k_q0, prior_sigma(x.k_q, 0), x.k_q, 0);
  add("com_x_m", x.com[0], std::sqrt(C(x.com, 0, x.com, 0)), 0.0, prior_sigma(x.com, 0), x.com, 0);
  add("com_y_m", x.com[1], std::sqrt(C(x.com, 1, x.com, 1)), 0.0, prior_sigma(x.com, 1), x.com, 1);
  add("motor_time_constant_s", x.tau[0], std::sqrt(C(x.tau, 0, x.tau, 0)), 0.0, prior_sigma(x.tau, 0), x.tau, 0);
  for (int i = 0; i < 3; ++i) {
    add(std::string("accel_bias_") + axes[i] + "_mps2", x.b_a[i], std::sqrt(C(x.b_a, i, x.b_a, i)), 0.0,
        prior_sigma(x.b_a, i), x.b_a, i);
  }
  for (int i = 0; i < 3; ++i) {
    add(std::string("gyro_bias_") + axes[i] + "_radps", x.b_g[i], std::sqrt(C(x.b_g, i, x.b_g, i)), 0.0,
        prior_sigma(x.b_g, i), x.b_g, i);
  }
  out.motor_time_constant_s = x.tau[0];
  out.motor_time_constant_sigma_s = std::sqrt(C(x.tau, 0, x.tau, 0));
  out.com_offset_B_m = Vec3d(x.com[0], x.com[1], 0.0);

  // ---- the vehicle in the simulator's schema ----
  VehicleParams& v = out.vehicle;
  v.name = "identified";
  v.mass_kg = mass;
  v.arm_length_m = l;
  v.inertia_B_kgm2 << x.j_diag[0], x.j_prod[0], x.j_prod[1], x.j_prod[0], x.j_diag[1], x.j_prod[2], x.j_prod[1],
      x.j_prod[2], x.j_diag[2];
  v.inertia_B_kgm2 *= c;
  Vec3d& drag = o.drag_in_body_frame ? v.rotor_drag_B_Ns_per_m : v.drag_Ns_per_m;
  for (int i = 0; i < 3; ++i) {
    drag[i] = x.d[i] * mass;
    if (drag[i] < 0.0) {
      out.warnings.push_back(drag_name + axes[i] + " came out negative (" + Fmt(drag[i]) + " N s/m); written as 0");
      drag[i] = 0.0;
    }
  }
  v.yaw_moment_per_thrust_m = x.k_q[0];
  v.gravity_mps2 = g;
  // The lag goes into the vehicle only when the flight resolved it; a guess
  // at the prior would put a lag the data never showed into every tuning run.
  const IdentifiedParameter* tau_p = out.Find("motor_time_constant_s");
  out.motor_time_constant_resolved = tau_p->status == "excited";
  if (out.motor_time_constant_resolved && x.tau[0] > 3.0 * tau_p->sigma) {
    v.motor_dynamics.time_constant_s = x.tau[0];
  } else if (!out.motor_time_constant_resolved && tau_p->status != "held") {
    out.warnings.push_back("the motor time constant is not resolved by this flight (" + Fmt(x.tau[0] * 1e3, 3) +
                           " +- " + Fmt(tau_p->sigma * 1e3, 3) + " ms, " + tau_p->status +
                           "): the vehicle file has no motor lag; fly fast thrust changes to identify it");
  }
  const std::string problem_text = ValidateVehicle(v);
  if (!problem_text.empty()) out.warnings.push_back("the identified vehicle is not physical: " + problem_text);

  for (const auto& p : out.parameters) {
    if (p.status == "at prior" && p.name.find("bias") == std::string::npos) {
      out.warnings.push_back(p.name + " was not excited by this flight: it stays at its prior (" + Fmt(p.prior) +
                             " +- " + Fmt(p.prior_sigma) + ")");
    }
  }

  // ---- report ----
  std::ostringstream r;
  r << "# Vehicle identification\n\n"
    << "Log: `" << dir << "`; " << out.windows << " windows of " << n << " IMU samples (" << Fmt(n * dt_imu) << " s), "
    << dropped << " dropped (pose gap or no command); " << summary.iterations.size()
    << " solver iterations, final cost " << Fmt(summary.final_cost) << ".\n\n"
    << (mass_known ? "Mass given (" + Fmt(o.known_mass_kg) + " kg): the commands' thrust gain is estimated.\n\n"
                   : "Motor commands taken as true thrusts (gain 1): the mass is 1 / thrust_gain_per_kg.\n\n")
    << "Residual spread after the fit (1.4826 MAD): force " << Fmt(sig_f[0], 3) << ", " << Fmt(sig_f[1], 3) << ", "
    << Fmt(sig_f[2], 3) << " m/s^2; angular acceleration " << Fmt(sig_m[0], 3) << ", " << Fmt(sig_m[1], 3) << ", "
    << Fmt(sig_m[2], 3) << " rad/s^2.\n\n"
    << "Status: posterior sigma / prior sigma below " << o.excited_ratio << " = excited, above " << o.at_prior_ratio
    << " = at prior (the flight did not determine it), between = weak.\n\n"
    << "| parameter | estimate | sigma | prior | prior sigma | sigma / prior sigma | status |\n"
    << "|---|---|---|---|---|---|---|\n";
  for (const auto& p : out.parameters) {
    r << "| " << p.name << " | " << Fmt(p.estimate, 5) << " | " << Fmt(p.sigma, 3) << " | " << Fmt(p.prior, 4) << " | "
      << Fmt(p.prior_sigma, 3) << " | " << Fmt(p.Ratio(), 3) << " | " << p.status << " |\n";
  }
  r << "\nThe centre-of-mass height is not identified (the rotor thrusts act along z; it would show only in an IMU "
       "lever arm) and is reported as 0.\n";
  if (!out.warnings.empty()) {
    r << "\n## Warnings\n\n";
    for (const auto& w : out.warnings) r << "- " << w << "\n";
  }
  out.report_markdown = r.str();
  return out;
}

std::string VehicleIdentificationYaml(const VehicleIdentification& id) {
  const VehicleParams& v = id.vehicle;
  const auto num = [](double x) { return io::ExactNumber(x); };
  std::ostringstream y;
  y << "# Identified by `quadsmc calibrate --method vehicle` (docs/calibration.md).\n"
    << "name: " << v.name << "\n"
    << "mass_kg: " << num(v.mass_kg) << "\n"
    << "arm_length_m: " << num(v.arm_length_m) << "\n"
    << "inertia_kgm2: [";
  for (int r = 0; r < 3; ++r) {
    y << (r ? ", " : "") << "[" << num(v.inertia_B_kgm2(r, 0)) << ", " << num(v.inertia_B_kgm2(r, 1)) << ", "
      << num(v.inertia_B_kgm2(r, 2)) << "]";
  }
  y << "]\n"
    << "drag_Ns_per_m: [" << num(v.drag_Ns_per_m[0]) << ", " << num(v.drag_Ns_per_m[1]) << ", "
    << num(v.drag_Ns_per_m[2]) << "]\n";
  if (!v.rotor_drag_B_Ns_per_m.isZero(0.0)) {
    y << "rotor_drag_Ns_per_m: [" << num(v.rotor_drag_B_Ns_per_m[0]) << ", " << num(v.rotor_drag_B_Ns_per_m[1]) << ", "
      << num(v.rotor_drag_B_Ns_per_m[2]) << "]   # body frame: F = -R D R^T v\n";
  }
  y << "yaw_moment_per_thrust_m: " << num(v.yaw_moment_per_thrust_m) << "\n"
    << "gravity_mps2: " << num(v.gravity_mps2) << "\n"
    << "motors:\n  limits: false   # not identified: set the real limits by hand\n";
  if (v.motor_dynamics.time_constant_s > 0.0) {
    y << "  time_constant_s: " << num(v.motor_dynamics.time_constant_s) << "   # identified (see below)\n";
  }
  y << "identification:   # not read by the simulator\n"
    << "  com_offset_B_m: [" << num(id.com_offset_B_m[0]) << ", " << num(id.com_offset_B_m[1]) << ", 0]\n"
    << "  motor_time_constant_s: " << num(id.motor_time_constant_s) << "\n"
    << "  parameters:\n";
  for (const auto& p : id.parameters) {
    y << "    " << p.name << ": {estimate: " << num(p.estimate) << ", sigma: " << num(p.sigma)
      << ", prior_sigma: " << num(p.prior_sigma) << ", status: " << p.status << "}\n";
  }
  return y.str();
}

}  // namespace quadsmc::calibration
