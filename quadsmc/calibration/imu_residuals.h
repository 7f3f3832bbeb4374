// Ceres residuals of the multi-position static IMU calibration (the idea of
// Tedaldi, Pretto, Menegatti, ICRA 2014; own implementation).
//
// Sensor model: calibrated = M (measured - b). For the accelerometer M is
// upper triangular (scale on the diagonal, non-orthogonality above it): a
// rotation of the sensor frame cannot be seen in |a| = g, so the calibrated
// frame is fixed to the accelerometer's own x axis and xy plane.
#pragma once

#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include <Eigen/Core>

#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {

/// Upper-triangular accelerometer matrix from its 6 parameters
/// [sx, sy, sz, m_xy, m_xz, m_yz] (row-major above the diagonal).
template <typename T>
Eigen::Matrix<T, 3, 3> AccelMatrix(const T* m) {
  Eigen::Matrix<T, 3, 3> M;
  M << m[0], m[3], m[4],  //
      T(0), m[1], m[5],   //
      T(0), T(0), m[2];
  return M;
}

/// One static pose: r = g - | M_a (a_mean - b_a) |   [m/s^2]
class StaticGravityResidual {
 public:
  StaticGravityResidual(const Eigen::Vector3d& a_mean_B, double gravity) : a_mean_B_(a_mean_B), gravity_(gravity) {}

  /// @param m accel matrix parameters [6] @param b_a accel bias [3] [m/s^2]
  template <typename T>
  bool operator()(const T* const m, const T* const b_a_ptr, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_a(b_a_ptr);
    r[0] = T(gravity_) - (AccelMatrix(m) * (a_mean_B_.cast<T>() - b_a)).norm();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& a_mean_B, double gravity) {
    return new ceres::AutoDiffCostFunction<StaticGravityResidual, 1, 6, 3>(
        new StaticGravityResidual(a_mean_B, gravity));
  }

 private:
  const Eigen::Vector3d a_mean_B_;  // mean raw specific force over the pose [m/s^2]
  const double gravity_;            // [m/s^2]
};

/// Between two consecutive static poses k and k+1, with u = unit gravity
/// direction from the calibrated accelerometer (held fixed):
///   r = u_{k+1} - R_{k,k+1}^T u_k   [1]
/// where R_{k,k+1} integrates the calibrated gyro M_g (w_m - b_g) over the
/// motion (midpoint rule on SO(3)). b_g is held fixed (from the initial rest).
class GyroGravityResidual {
 public:
  GyroGravityResidual(std::vector<Eigen::Vector3d> w_m_B, std::vector<double> dt, const Eigen::Vector3d& b_g,
                      const Eigen::Vector3d& u_k_B, const Eigen::Vector3d& u_k1_B)
      : w_m_B_(std::move(w_m_B)), dt_(std::move(dt)), b_g_(b_g), u_k_B_(u_k_B), u_k1_B_(u_k1_B) {}

  /// @param g gyro matrix, row-major [9] @param r residual [3]
  template <typename T>
  bool operator()(const T* const g, T* r_ptr) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 3, Eigen::RowMajor>> M_g(g);
    Eigen::Matrix<T, 3, 3> R = Eigen::Matrix<T, 3, 3>::Identity();
    for (std::size_t i = 0; i + 1 < w_m_B_.size(); ++i) {
      const Eigen::Matrix<T, 3, 1> w_mid =
          M_g * (T(0.5) * (w_m_B_[i] + w_m_B_[i + 1]) - b_g_).template cast<T>();
      R = R * ExpSO3<T>(Eigen::Matrix<T, 3, 1>(w_mid * T(dt_[i])));
    }
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(r_ptr);
    r = u_k1_B_.cast<T>() - R.transpose() * u_k_B_.cast<T>();
    return true;
  }

  static ceres::CostFunction* Create(std::vector<Eigen::Vector3d> w_m_B, std::vector<double> dt,
                                     const Eigen::Vector3d& b_g, const Eigen::Vector3d& u_k_B,
                                     const Eigen::Vector3d& u_k1_B) {
    return new ceres::AutoDiffCostFunction<GyroGravityResidual, 3, 9>(
        new GyroGravityResidual(std::move(w_m_B), std::move(dt), b_g, u_k_B, u_k1_B));
  }

 private:
  const std::vector<Eigen::Vector3d> w_m_B_;  // raw gyro samples over the motion [rad/s]
  const std::vector<double> dt_;              // dt_[i] = t_{i+1} - t_i [s]
  const Eigen::Vector3d b_g_;                 // [rad/s]
  const Eigen::Vector3d u_k_B_, u_k1_B_;      // unit gravity directions in B at poses k, k+1
};

}  // namespace quadsmc::calibration
