// Ceres residuals of the UWB range model and of the priors on its parameters.
//
// Range model (docs/calibration.md, "Range model"):
//   rho = (1 + s) * | p_WA - p_WT | + b_A + noise,
//   p_WT = p_WB + R_WB * (tag_offset_B + dtag_B),
// with p_WA the anchor position, b_A the anchor's range bias [m], s a range
// scale shared by all anchors (dimensionless, 0 = nominal), tag_offset_B the
// lever arm of log.yaml and dtag_B an estimated correction to it [m].
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include <Eigen/Core>

namespace quadsmc::calibration {

/// r = (rho_meas - rho_model(p_WA, b_A, s, dtag_B)) / sigma   [1]
/// Pose of B (p_WB, R_WB) comes from interpolated truth and is held fixed.
class RangeResidual {
 public:
  RangeResidual(const Eigen::Vector3d& p_WB, const Eigen::Matrix3d& R_WB, const Eigen::Vector3d& tag_offset_B,
                double range, double sigma)
      : p_WB_(p_WB), R_WB_(R_WB), tag_offset_B_(tag_offset_B), range_(range), sigma_(sigma) {}

  /// @param p_WA anchor position [3] @param b_A range bias [1] @param s scale [1]
  /// @param dtag_B tag offset correction [3] @param r residual [1]
  template <typename T>
  bool operator()(const T* const p_WA_ptr, const T* const b_A, const T* const s, const T* const dtag_B_ptr,
                  T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WA(p_WA_ptr);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> dtag_B(dtag_B_ptr);
    const Eigen::Matrix<T, 3, 1> p_WT =
        p_WB_.cast<T>() + R_WB_.cast<T>() * (tag_offset_B_.cast<T>() + dtag_B);
    const T d = (p_WA - p_WT).norm();
    r[0] = (T(range_) - ((T(1) + s[0]) * d + b_A[0])) / T(sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& p_WB, const Eigen::Matrix3d& R_WB,
                                     const Eigen::Vector3d& tag_offset_B, double range, double sigma) {
    return new ceres::AutoDiffCostFunction<RangeResidual, 1, 3, 1, 1, 3>(
        new RangeResidual(p_WB, R_WB, tag_offset_B, range, sigma));
  }

 private:
  const Eigen::Vector3d p_WB_;
  const Eigen::Matrix3d R_WB_;
  const Eigen::Vector3d tag_offset_B_;
  const double range_;  // [m]
  const double sigma_;  // [m]
};

/// Gaussian prior on an N-vector: r = (x - x_prior) / sigma   [1]
/// (anchor positions from anchors.yaml; zero-mean priors on bias, scale and
/// tag offset correction).
template <int N>
class VectorPriorResidual {
 public:
  VectorPriorResidual(const Eigen::Matrix<double, N, 1>& x_prior, double sigma) : x_prior_(x_prior), sigma_(sigma) {}

  template <typename T>
  bool operator()(const T* const x_ptr, T* r_ptr) const {
    const Eigen::Map<const Eigen::Matrix<T, N, 1>> x(x_ptr);
    Eigen::Map<Eigen::Matrix<T, N, 1>> r(r_ptr);
    r = (x - x_prior_.template cast<T>()) / T(sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix<double, N, 1>& x_prior, double sigma) {
    return new ceres::AutoDiffCostFunction<VectorPriorResidual, N, N>(new VectorPriorResidual(x_prior, sigma));
  }

 private:
  const Eigen::Matrix<double, N, 1> x_prior_;
  const double sigma_;
};

}  // namespace quadsmc::calibration
