// Ceres residuals of vehicle identification (docs/calibration.md, "Vehicle
// identification"): the translational and rotational equations of motion
// averaged over short windows (equation error, not output error), so that each
// window is one small residual and the problem needs no trajectory states.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <Eigen/LU>

namespace quadsmc::calibration {

/// Specific force averaged over a window of IMU samples:
///   r = (a_mean - (a_T (u_mean - tau u_rate) e3 - A d + b_a)) / sigma
/// a_mean: mean accelerometer reading [m/s^2] (B); u_mean: mean commanded total
/// thrust [N]; u_rate: its rate of change between the window ends [N/s] (the
/// first-order motor lag delays the applied thrust by tau); A = mean of
/// R_WB^T diag(v_WB_W) over the samples, so that A d is the mean drag
/// acceleration in B for d = K / m [1/s]; b_a the accelerometer bias.
/// Parameters: a_T [1/kg] (1), d (3), b_a (3), tau [s] (1).
struct ForceWindowResidual {
  ForceWindowResidual(const Eigen::Vector3d& a_mean, double u_mean, double u_rate, const Eigen::Matrix3d& A,
                      const Eigen::Vector3d& sigma)
      : a_mean_(a_mean), u_mean_(u_mean), u_rate_(u_rate), A_(A), inv_sigma_(sigma.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* a_T, const T* d, const T* b_a, const T* tau, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> d_v(d), b(b_a);
    Eigen::Matrix<T, 3, 1> pred = -(A_.cast<T>() * d_v) + b;
    pred[2] += a_T[0] * (T(u_mean_) - tau[0] * T(u_rate_));
    for (int i = 0; i < 3; ++i) r[i] = (T(a_mean_[i]) - pred[i]) * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& a_mean, double u_mean, double u_rate,
                                     const Eigen::Matrix3d& A, const Eigen::Vector3d& sigma) {
    return new ceres::AutoDiffCostFunction<ForceWindowResidual, 3, 1, 3, 3, 1>(
        new ForceWindowResidual(a_mean, u_mean, u_rate, A, sigma));
  }

  const Eigen::Vector3d a_mean_;
  const double u_mean_;
  const double u_rate_;
  const Eigen::Matrix3d A_;
  const Eigen::Vector3d inv_sigma_;
};

/// Euler's equation averaged over a window between two gyro samples, as an
/// angular-acceleration error (the space the gyro noise lives in, so that a
/// flight without moments cannot be fitted by shrinking J):
///   r = ((w_end - w_start) / dt - J^-1 (M(T_app) - mean(w x J w))) / sigma
/// with w = w_m - b_g, mean(w x J w) from the window's second moment
/// P = mean(w_m w_m^T) and mean w_m (bilinear, so the bias enters exactly),
/// T_app = T_mean - tau T_rate per motor, and the moments about the centre of
/// mass c = (c_x, c_y) of eq. (5) shifted by the offset:
///   M_x = l (T2 - T4) - c_y sum T,  M_y = l (T3 - T1) + c_x sum T,
///   M_z = k_Q (T1 - T2 + T3 - T4).
/// Parameters: J diagonal (3), J products xy, xz, yz (3), k_Q [m] (1),
/// c [m] (2), tau [s] (1), b_g [rad/s] (3).
struct MomentWindowResidual {
  MomentWindowResidual(const Eigen::Vector3d& dw_rate, const Eigen::Matrix3d& P, const Eigen::Vector3d& w_mean,
                       const Eigen::Vector4d& T_mean, const Eigen::Vector4d& T_rate, double arm_length_m,
                       const Eigen::Vector3d& sigma)
      : dw_rate_(dw_rate),
        P_(P),
        w_mean_(w_mean),
        T_mean_(T_mean),
        T_rate_(T_rate),
        l_(arm_length_m),
        inv_sigma_(sigma.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* j_diag, const T* j_prod, const T* k_q, const T* com, const T* tau, const T* b_g,
                  T* r) const {
    Eigen::Matrix<T, 3, 3> J;
    J << j_diag[0], j_prod[0], j_prod[1], j_prod[0], j_diag[1], j_prod[2], j_prod[1], j_prod[2], j_diag[2];
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b(b_g);
    const Eigen::Matrix<T, 3, 1> wm = w_mean_.cast<T>();
    // mean((w_m - b)(w_m - b)^T) = P - b wm^T - wm b^T + b b^T
    const Eigen::Matrix<T, 3, 3> Pc = P_.cast<T>() - b * wm.transpose() - wm * b.transpose() + b * b.transpose();
    const Eigen::Matrix<T, 3, 3> Q = J * Pc;  // mean(w x J w)_i = eps_ijk Q_kj
    const Eigen::Matrix<T, 3, 1> gyro(Q(2, 1) - Q(1, 2), Q(0, 2) - Q(2, 0), Q(1, 0) - Q(0, 1));
    Eigen::Matrix<T, 4, 1> Ta;
    for (int i = 0; i < 4; ++i) Ta[i] = T(T_mean_[i]) - tau[0] * T(T_rate_[i]);
    const T sum = Ta.sum();
    const Eigen::Matrix<T, 3, 1> M(T(l_) * (Ta[1] - Ta[3]) - com[1] * sum, T(l_) * (Ta[2] - Ta[0]) + com[0] * sum,
                                   k_q[0] * (Ta[0] - Ta[1] + Ta[2] - Ta[3]));
    const Eigen::Matrix<T, 3, 1> e = dw_rate_.cast<T>() - J.inverse() * (M - gyro);
    for (int i = 0; i < 3; ++i) r[i] = e[i] * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& dw_rate, const Eigen::Matrix3d& P,
                                     const Eigen::Vector3d& w_mean, const Eigen::Vector4d& T_mean,
                                     const Eigen::Vector4d& T_rate, double arm_length_m, const Eigen::Vector3d& sigma) {
    return new ceres::AutoDiffCostFunction<MomentWindowResidual, 3, 3, 3, 1, 2, 1, 3>(
        new MomentWindowResidual(dw_rate, P, w_mean, T_mean, T_rate, arm_length_m, sigma));
  }

  const Eigen::Vector3d dw_rate_;
  const Eigen::Matrix3d P_;
  const Eigen::Vector3d w_mean_;
  const Eigen::Vector4d T_mean_;
  const Eigen::Vector4d T_rate_;
  const double l_;
  const Eigen::Vector3d inv_sigma_;
};

}  // namespace quadsmc::calibration
