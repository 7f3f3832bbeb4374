// Ceres residuals of the flight self-calibration (no truth): IMU factors
// between keyframes, range factors at the range times, and the gauge.
//
// IMU model (docs/estimation.md): w_m = w_WB_B + b_g, a_m = R_WB^T (a_W + g e3) + b_a.
// Biases are constant over the log. Each IMU factor holds the increments
// preintegrated from the raw samples at the solver pass's bias, with their
// exact bias derivatives there (first order in the bias change; the passes
// re-linearise).
#pragma once

#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {

/// One integration step: measured rates held over dt [s].
struct ImuStep {
  Eigen::Vector3d w_m_B{Eigen::Vector3d::Zero()};  ///< [rad/s]
  Eigen::Vector3d a_m_B{Eigen::Vector3d::Zero()};  ///< [m/s^2]
  double dt{};                                     ///< [s]
};

/// Preintegrated IMU from the first step's start: rotation dq (B_i to B_t),
/// velocity and position increments in B_i, without gravity [m/s], [m].
template <typename T>
struct Preintegrated {
  Eigen::Quaternion<T> dq{Eigen::Quaternion<T>::Identity()};
  Eigen::Matrix<T, 3, 1> dv{Eigen::Matrix<T, 3, 1>::Zero()};
  Eigen::Matrix<T, 3, 1> dp{Eigen::Matrix<T, 3, 1>::Zero()};
  T dt{0};
};

template <typename T>
Preintegrated<T> Preintegrate(const std::vector<ImuStep>& steps, const T* b_g_ptr, const T* b_a_ptr) {
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_g(b_g_ptr);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_a(b_a_ptr);
  Preintegrated<T> x;
  for (const auto& s : steps) {
    const T dt(s.dt);
    const Eigen::Matrix<T, 3, 1> phi = (s.w_m_B.cast<T>() - b_g) * dt;
    // The step's specific force is the mean of its end samples, so it is
    // rotated by the attitude at mid-step, dq Exp(phi / 2), to first order
    // f + (phi / 2) x f: with the attitude at the step's start instead, the
    // rotation during the step (|phi| / 2 ~ 2.5 mrad at 1 rad/s and 200 Hz)
    // tilts the 9.8 m/s^2 of thrust by a coherent ~0.025 m/s^2, which the
    // IMU factors, stiff at 0.02 m/s^2 of noise per sample, do not forgive.
    const Eigen::Matrix<T, 3, 1> f = s.a_m_B.cast<T>() - b_a;
    const Eigen::Matrix<T, 3, 1> a = x.dq * Eigen::Matrix<T, 3, 1>(f + T(0.5) * phi.cross(f));
    x.dp += x.dv * dt + T(0.5) * a * dt * dt;
    x.dv += a * dt;
    x.dq = x.dq * QuaternionExp<T>(phi);
    x.dt += dt;
  }
  return x;
}

/// Preintegrated increments at a linearisation bias (b_g0, b_a0) with their
/// exact first derivatives there (forward-mode over the 6 bias components):
/// dq(b) = dq0 Exp(J_R_g db_g), dv(b) = dv0 + J_v_g db_g + J_v_a db_a, same for
/// dp. dv and dp are linear in b_a, so only the b_g dependence is first order
/// (its second-order term is ~(|db_g| dt)^2 ~ 1e-8 for 0.1 rad/s x 0.1 s).
struct LinearisedPreintegration {
  Eigen::Quaterniond dq0{Eigen::Quaterniond::Identity()};
  Eigen::Vector3d dv0{Eigen::Vector3d::Zero()}, dp0{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d J_R_g{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d J_v_g{Eigen::Matrix3d::Zero()}, J_v_a{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d J_p_g{Eigen::Matrix3d::Zero()}, J_p_a{Eigen::Matrix3d::Zero()};
  Eigen::Vector3d b_g0{Eigen::Vector3d::Zero()}, b_a0{Eigen::Vector3d::Zero()};
  double dt{};
};

inline LinearisedPreintegration Linearise(const std::vector<ImuStep>& steps, const Eigen::Vector3d& b_g0,
                                          const Eigen::Vector3d& b_a0) {
  using J = ceres::Jet<double, 6>;
  J b_g[3], b_a[3];
  for (int k = 0; k < 3; ++k) {
    b_g[k] = J(b_g0[k], k);
    b_a[k] = J(b_a0[k], 3 + k);
  }
  const Preintegrated<J> d = Preintegrate<J>(steps, b_g, b_a);
  LinearisedPreintegration l;
  l.b_g0 = b_g0;
  l.b_a0 = b_a0;
  l.dt = d.dt.a;
  l.dq0 = Eigen::Quaterniond(d.dq.w().a, d.dq.x().a, d.dq.y().a, d.dq.z().a);
  for (int k = 0; k < 3; ++k) {
    l.dv0[k] = d.dv[k].a;
    l.dp0[k] = d.dp[k].a;
  }
  for (int j = 0; j < 3; ++j) {
    // dq0 Exp(phi) ~ dq0 (1, phi / 2): column j of J_R_g is 2 vec(dq0^-1 d(dq)/db_gj).
    const Eigen::Quaterniond ddq(d.dq.w().v[j], d.dq.x().v[j], d.dq.y().v[j], d.dq.z().v[j]);
    l.J_R_g.col(j) = 2.0 * (l.dq0.conjugate() * ddq).vec();
    for (int k = 0; k < 3; ++k) {
      l.J_v_g(k, j) = d.dv[k].v[j];
      l.J_v_a(k, j) = d.dv[k].v[3 + j];
      l.J_p_g(k, j) = d.dp[k].v[j];
      l.J_p_a(k, j) = d.dp[k].v[3 + j];
    }
  }
  return l;
}

/// IMU factor between keyframes i and j (9 residuals, whitened):
///   r_R = 2 vec(dq^-1 q_i^-1 q_j) / sigma_R                                 [1]
///   r_v = (R_i^T (v_j - v_i - g_W dt) - dv) / sigma_v                        [1]
///   r_p = (R_i^T (p_j - p_i - v_i dt - g_W dt^2 / 2) - dp) / sigma_p          [1]
/// with g_W = -g e3 and sigmas from white-noise densities (cross terms
/// ignored): sigma_R = n_g sqrt(dt), sigma_v = n_a sqrt(dt), sigma_p = n_a dt^1.5 / sqrt(3).
/// The increments are those of LinearisedPreintegration at the current bias
/// (the solver re-linearises them between passes).
class ImuFactor {
 public:
  ImuFactor(LinearisedPreintegration d, double gravity_mps2, double gyro_noise_density, double accel_noise_density)
      : d_(std::move(d)), gravity_mps2_(gravity_mps2), n_g_(gyro_noise_density), n_a_(accel_noise_density) {}

  template <typename T>
  bool operator()(const T* const p_i, const T* const v_i, const T* const q_i, const T* const p_j, const T* const v_j,
                  const T* const q_j, const T* const b_g_ptr, const T* const b_a_ptr, T* r) const {
    using Vec = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Vec> pi(p_i), vi(v_i), pj(p_j), vj(v_j), b_g(b_g_ptr), b_a(b_a_ptr);
    const Eigen::Map<const Eigen::Quaternion<T>> qi(q_i), qj(q_j);
    const Vec db_g = b_g - d_.b_g0.cast<T>(), db_a = b_a - d_.b_a0.cast<T>();
    const Eigen::Quaternion<T> dq = d_.dq0.cast<T>() * QuaternionExp<T>(Vec(d_.J_R_g.cast<T>() * db_g));
    const Vec dv = d_.dv0.cast<T>() + d_.J_v_g.cast<T>() * db_g + d_.J_v_a.cast<T>() * db_a;
    const Vec dp = d_.dp0.cast<T>() + d_.J_p_g.cast<T>() * db_g + d_.J_p_a.cast<T>() * db_a;
    const T dt(d_.dt);
    const Vec g_W(T(0), T(0), T(-gravity_mps2_));
    Eigen::Quaternion<T> e = dq.conjugate() * qi.conjugate() * qj;
    if (e.w() < T(0)) e.coeffs() = -e.coeffs();
    const T sdt(std::sqrt(d_.dt));
    const Vec r_R = T(2) * e.vec() / (T(n_g_) * sdt);
    const Vec r_v = (qi.conjugate() * (vj - vi - g_W * dt) - dv) / (T(n_a_) * sdt);
    const Vec r_p =
        (qi.conjugate() * (pj - pi - vi * dt - T(0.5) * g_W * dt * dt) - dp) / (T(n_a_) * dt * sdt / T(std::sqrt(3.0)));
    for (int k = 0; k < 3; ++k) {
      r[k] = r_R[k];
      r[3 + k] = r_v[k];
      r[6 + k] = r_p[k];
    }
    return true;
  }

  static ceres::CostFunction* Create(LinearisedPreintegration d, double gravity_mps2, double n_g, double n_a) {
    return new ceres::AutoDiffCostFunction<ImuFactor, 9, 3, 3, 4, 3, 3, 4, 3, 3>(
        new ImuFactor(std::move(d), gravity_mps2, n_g, n_a));
  }

 private:
  const LinearisedPreintegration d_;
  const double gravity_mps2_;  // [m/s^2]
  const double n_g_;           // [rad/s/sqrt(Hz)]
  const double n_a_;           // [m/s^2/sqrt(Hz)]
};

/// Range at time t between keyframes (t_i <= t < t_j), tag pose propagated
/// from keyframe i with the IMU increments (dq, dp over tau = t - t_i)
/// preintegrated at the current bias estimate and held fixed:
///   p_WB(t) = p_i + v_i tau + g_W tau^2 / 2 + R_i dp,  R_WB(t) = R_i dR
///   r = (rho - (|p_WA - p_WB(t) - R_WB(t) (tag_offset_B + dtag_B)| + b)) / sigma     [1]
/// Holding the increments fixed ignores their bias dependence, which is at
/// most |db_a| tau^2 / 2 + |db_g| tau |tag_offset_B| (< 1 mm for tau <= 0.1 s
/// and bias changes below 0.2 m/s^2 and 0.05 rad/s); the bias is carried by
/// the IMU factors and the increments are recomputed between solver passes.
class FlightRangeFactor {
 public:
  FlightRangeFactor(const Eigen::Quaterniond& dq, const Eigen::Vector3d& dp, double tau, double gravity_mps2,
                    const Eigen::Vector3d& tag_offset_B, double range, double sigma)
      : dq_(dq),
        dp_(dp),
        tau_(tau),
        gravity_mps2_(gravity_mps2),
        tag_offset_B_(tag_offset_B),
        range_(range),
        sigma_(sigma) {}

  template <typename T>
  bool operator()(const T* const p_i, const T* const v_i, const T* const q_i, const T* const p_WA_ptr, const T* const b,
                  const T* const dtag_B_ptr, T* r) const {
    using Vec = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Vec> pi(p_i), vi(v_i), p_WA(p_WA_ptr), dtag_B(dtag_B_ptr);
    const Eigen::Map<const Eigen::Quaternion<T>> qi(q_i);
    const Vec g_W(T(0), T(0), T(-gravity_mps2_));
    const T tau(tau_);
    const Vec p_WB = pi + vi * tau + T(0.5) * g_W * tau * tau + qi * dp_.cast<T>();
    const Vec p_WT = p_WB + (qi * dq_.cast<T>()) * (tag_offset_B_.cast<T>() + dtag_B);
    r[0] = (T(range_) - ((p_WA - p_WT).norm() + b[0])) / T(sigma_);
    return true;
  }

  /// The factor with the analytic Jacobians of AnalyticFlightRangeCost.
  static ceres::CostFunction* Create(const Eigen::Quaterniond& dq, const Eigen::Vector3d& dp, double tau,
                                     double gravity_mps2, const Eigen::Vector3d& tag_offset_B, double range,
                                     double sigma);
  /// The same residual differentiated by Ceres' automatic differentiation.
  static ceres::CostFunction* CreateAutoDiff(const Eigen::Quaterniond& dq, const Eigen::Vector3d& dp, double tau,
                                             double gravity_mps2, const Eigen::Vector3d& tag_offset_B, double range,
                                             double sigma) {
    return new ceres::AutoDiffCostFunction<FlightRangeFactor, 1, 3, 3, 4, 3, 1, 3>(
        new FlightRangeFactor(dq, dp, tau, gravity_mps2, tag_offset_B, range, sigma));
  }

 private:
  friend class AnalyticFlightRangeCost;
  const Eigen::Quaterniond dq_;  // B_i to B_t
  const Eigen::Vector3d dp_;     // [m] in B_i, without gravity
  const double tau_;             // [s]
  const double gravity_mps2_;
  const Eigen::Vector3d tag_offset_B_;
  const double range_;
  const double sigma_;
};

/// FlightRangeFactor with hand-written Jacobians (the range factors are most
/// of the flight problem's evaluations). With e = p_WA - p_WT, n = |e| and
/// g = e^T / (n sigma): dr/dp_i = g, dr/dv_i = tau g, dr/dp_WA = -g,
/// dr/db = -1 / sigma, dr/ddtag_B = g R(q_i dq), and dr/dq_i = g d(q_i w)/dq_i
/// for w = dp + dq (tag_offset_B + dtag_B), differentiated in the quaternion's
/// storage (x, y, z, w) through q w = w + 2 q_w (u x w) + 2 u x (u x w), u the
/// vector part, the form the automatic differentiation of Eigen's rotation
/// sees: d/du = -2 q_w [w]x + 2 (u w^T + (u . w) I - 2 w u^T), d/dq_w = 2 u x w.
/// Both agree on the unit sphere, so the manifold's tangent Jacobian is the same.
class AnalyticFlightRangeCost : public ceres::SizedCostFunction<1, 3, 3, 4, 3, 1, 3> {
 public:
  explicit AnalyticFlightRangeCost(FlightRangeFactor f) : f_(std::move(f)) {}

  bool Evaluate(double const* const* x, double* r, double** jac) const override {
    Row(f_.dq_, f_.dp_, f_.tau_, f_.range_, f_.gravity_mps2_, f_.tag_offset_B_, f_.sigma_, x, r, jac);
    return true;
  }

  /// The residual and, for each non-null row pointer of `jac` (blocks p_i,
  /// v_i, q_i, p_WA, b, dtag_B), its row of the Jacobian: the formulas above.
  static void Row(const Eigen::Quaterniond& dq, const Eigen::Vector3d& dp, double tau, double range,
                  double gravity_mps2, const Eigen::Vector3d& tag_offset_B, double sigma, double const* const* x,
                  double* r, double* const* jac) {
    using Vec = Eigen::Vector3d;
    const Eigen::Map<const Vec> pi(x[0]), vi(x[1]), p_WA(x[3]), dtag_B(x[5]);
    const Eigen::Map<const Eigen::Quaterniond> qi(x[2]);
    const Vec g_W(0.0, 0.0, -gravity_mps2);
    const Vec w = dp + dq * (tag_offset_B + dtag_B);
    const Vec e = p_WA - (pi + vi * tau + 0.5 * g_W * tau * tau + qi * w);
    const double n = e.norm();
    r[0] = (range - (n + x[4][0])) / sigma;
    if (jac == nullptr) return;
    const Eigen::RowVector3d g = e.transpose() / (n * sigma);
    const auto row = [](double* j) { return Eigen::Map<Eigen::RowVector3d>(j); };
    if (jac[0] != nullptr) row(jac[0]) = g;
    if (jac[1] != nullptr) row(jac[1]) = tau * g;
    if (jac[2] != nullptr) {
      const Vec u = qi.vec();
      const double s = qi.w();
      Eigen::Matrix3d w_hat;
      w_hat << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
      const Eigen::Matrix3d d_du =
          -2.0 * s * w_hat +
          2.0 * (u * w.transpose() + u.dot(w) * Eigen::Matrix3d::Identity() - 2.0 * w * u.transpose());
      Eigen::Map<Eigen::Matrix<double, 1, 4>> J(jac[2]);
      J.head<3>() = g * d_du;
      J[3] = g.dot(2.0 * u.cross(w));
    }
    if (jac[3] != nullptr) row(jac[3]) = -g;
    if (jac[4] != nullptr) jac[4][0] = -1.0 / sigma;
    if (jac[5] != nullptr) row(jac[5]) = g * (qi * dq).toRotationMatrix();
  }

 private:
  const FlightRangeFactor f_;
};

/// One range of a FlightRangeGroupCost: the increments from its keyframe to
/// the range time (at the pass's IMU bias) and the measured range [m].
struct GroupedRange {
  Eigen::Quaterniond dq{Eigen::Quaterniond::Identity()};
  Eigen::Vector3d dp{Eigen::Vector3d::Zero()};
  double tau{};
  double range{};
};

/// The ranges from one keyframe's interval to one anchor as one residual
/// block: residual i is range i's FlightRangeFactor residual through the
/// robust loss in square-root form (RobustRoot), so the block's cost r^T r / 2
/// is the sum of the per-range robust costs, with no loss function on the
/// block (Ceres would apply one to the block's whole norm). Same parameter
/// blocks as FlightRangeFactor. A long log holds millions of ranges: one
/// block per keyframe and anchor keeps Ceres's per-block bookkeeping (the
/// block, its cost function, the product terms of J^T J) to one per group.
class FlightRangeGroupCost : public ceres::CostFunction {
 public:
  FlightRangeGroupCost(std::vector<GroupedRange> ranges, double gravity_mps2, const Eigen::Vector3d& tag_offset_B,
                       double sigma, RobustLoss loss, double loss_scale)
      : ranges_(std::move(ranges)),
        gravity_mps2_(gravity_mps2),
        tag_offset_B_(tag_offset_B),
        sigma_(sigma),
        loss_(loss),
        loss_scale_(loss_scale) {
    set_num_residuals(static_cast<int>(ranges_.size()));
    *mutable_parameter_block_sizes() = {3, 3, 4, 3, 1, 3};
  }

  bool Evaluate(double const* const* x, double* r, double** jac) const override {
    constexpr int kSizes[6] = {3, 3, 4, 3, 1, 3};
    double* rows[6] = {};
    for (std::size_t i = 0; i < ranges_.size(); ++i) {
      const GroupedRange& g = ranges_[i];
      for (int k = 0; k < 6; ++k) {
        rows[k] = jac != nullptr && jac[k] != nullptr ? jac[k] + i * kSizes[k] : nullptr;
      }
      AnalyticFlightRangeCost::Row(g.dq, g.dp, g.tau, g.range, gravity_mps2_, tag_offset_B_, sigma_, x, &r[i],
                                   jac != nullptr ? rows : nullptr);
      const RootResidual u = RobustRoot(loss_, loss_scale_, r[i]);
      r[i] = u.value;
      for (int k = 0; k < 6 && jac != nullptr; ++k) {
        for (int c = 0; c < kSizes[k] && rows[k] != nullptr; ++c) rows[k][c] *= u.derivative;
      }
    }
    return true;
  }

 private:
  const std::vector<GroupedRange> ranges_;
  const double gravity_mps2_;
  const Eigen::Vector3d tag_offset_B_;
  const double sigma_;
  const RobustLoss loss_;
  const double loss_scale_;
};

inline ceres::CostFunction* FlightRangeFactor::Create(const Eigen::Quaterniond& dq, const Eigen::Vector3d& dp,
                                                      double tau, double gravity_mps2,
                                                      const Eigen::Vector3d& tag_offset_B, double range, double sigma) {
  return new AnalyticFlightRangeCost(FlightRangeFactor(dq, dp, tau, gravity_mps2, tag_offset_B, range, sigma));
}

/// Anchor-to-anchor range: r = (rho - (|p_A - p_B| + b_AA)) / sigma   [1],
/// through the robust loss in square-root form (RobustRoot), as the range
/// groups: the flight problem carries no Ceres loss function. With d = p_A -
/// p_B and u' = du/dr: du/dp_A = -u' d^T / (|d| sigma) = -du/dp_B, du/db_AA = -u' / sigma.
class AnchorAnchorRangeCost : public ceres::SizedCostFunction<1, 3, 3, 1> {
 public:
  AnchorAnchorRangeCost(double range, double sigma, RobustLoss loss, double loss_scale)
      : range_(range), sigma_(sigma), loss_(loss), loss_scale_(loss_scale) {}

  bool Evaluate(double const* const* x, double* r, double** jac) const override {
    const Eigen::Map<const Eigen::Vector3d> a(x[0]), b(x[1]);
    const Eigen::Vector3d d = a - b;
    const double n = d.norm();
    const RootResidual u = RobustRoot(loss_, loss_scale_, (range_ - (n + x[2][0])) / sigma_);
    r[0] = u.value;
    if (jac == nullptr) return true;
    const Eigen::RowVector3d g = u.derivative * d.transpose() / (n * sigma_);
    const auto row = [](double* j) { return Eigen::Map<Eigen::RowVector3d>(j); };
    if (jac[0] != nullptr) row(jac[0]) = -g;
    if (jac[1] != nullptr) row(jac[1]) = g;
    if (jac[2] != nullptr) jac[2][0] = -u.derivative / sigma_;
    return true;
  }

 private:
  const double range_;
  const double sigma_;
  const RobustLoss loss_;
  const double loss_scale_;
};

/// Gauge of the flight problem (4 residuals, stiff): the estimated anchors
/// keep the centroid c and the mean heading of their priors,
///   r_c   = (mean_i p_i - mean_i p_i_prior) / eps                       [1]
///   r_yaw = sum_i ((p_i - c) x (p_i_prior - c_prior))_z / (sum_i |d_i,xy|^2 eps)   [1]
/// Tilt needs no gauge: gravity in the IMU factors fixes it.
class AnchorGaugeResidual {
 public:
  AnchorGaugeResidual(std::vector<Eigen::Vector3d> p_prior, double eps) : p_prior_(std::move(p_prior)), eps_(eps) {
    c_prior_.setZero();
    for (const auto& p : p_prior_) c_prior_ += p / static_cast<double>(p_prior_.size());
    spread_ = 0.0;
    for (const auto& p : p_prior_) spread_ += (p - c_prior_).head<2>().squaredNorm();
  }

  template <typename T>
  bool operator()(T const* const* p, T* r) const {
    using Vec = Eigen::Matrix<T, 3, 1>;
    const int n = static_cast<int>(p_prior_.size());
    Vec c = Vec::Zero();
    for (int i = 0; i < n; ++i) c += Eigen::Map<const Vec>(p[i]) / T(n);
    T yaw(0);
    for (int i = 0; i < n; ++i) {
      const Vec d = Eigen::Map<const Vec>(p[i]) - c;
      const Eigen::Vector3d d0 = p_prior_[i] - c_prior_;
      yaw += d.x() * T(d0.y()) - d.y() * T(d0.x());
    }
    for (int k = 0; k < 3; ++k) r[k] = (c[k] - T(c_prior_[k])) / T(eps_);
    r[3] = yaw / T(spread_ * eps_);
    return true;
  }

  static ceres::CostFunction* Create(const std::vector<Eigen::Vector3d>& p_prior, double eps) {
    auto* f = new ceres::DynamicAutoDiffCostFunction<AnchorGaugeResidual, 4>(new AnchorGaugeResidual(p_prior, eps));
    for (std::size_t i = 0; i < p_prior.size(); ++i) f->AddParameterBlock(3);
    f->SetNumResiduals(4);
    return f;
  }

 private:
  const std::vector<Eigen::Vector3d> p_prior_;
  const double eps_;  // [m]
  Eigen::Vector3d c_prior_;
  double spread_{};
};

}  // namespace quadsmc::calibration
