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

#include "quadsmc/core/estimation/antenna_anisotropy.h"

namespace quadsmc::calibration {

// The degree-2 harmonic basis of the anisotropy is the one the sensor model
// and the EKF use (quadsmc/core/estimation/antenna_anisotropy.h).
using estimation::AnisotropyCoefficients;
using estimation::Degree2Harmonics;
using estimation::kAnisotropyTerms;

/// The tag's field uses the same degree-2 basis. Degrees 3 and 4 were tried
/// on real logs: they fit the ranges a little closer but, with the tag
/// nearly level, trade against the anchor positions.
inline constexpr int kTagAnisotropyTerms = kAnisotropyTerms;
using TagAnisotropyCoefficients = AnisotropyCoefficients;

/// Removes from an anchor's degree-2 basis its part that a constant and a
/// linear function of the direction can mimic over the directions the anchor
/// saw: f(u) - P^T [1; u], P the least-squares fit of f on [1; u]. A
/// constant is a range bias and c . u is to first order an anchor shift, so
/// the projected field cannot trade against the anchor's bias or position,
/// which an anchor that sees the tag from one side would otherwise let it do.
using AnisotropyProjection = Eigen::Matrix<double, 4, kAnisotropyTerms>;

/// The mean of the tag's degree-2 basis Y2(u_T) over the ranges of one
/// anchor. The tag's field enters that anchor's ranges as c_T . (Y2(u_T) -
/// m_T): its mean over the anchor's ranges is zero, so the field cannot shift
/// the anchor's mean range, which (for an anchor that sees the tag from a
/// narrow cone of directions) would trade against the anchor's distance. The
/// removed constants are per-anchor range biases -c_T . m_T: the model is
/// exactly "per-anchor bias + tag field c_T . Y2(u_T)".
using TagHarmonicMean = TagAnisotropyCoefficients;

/// Direction-dependent range bias [m]: c_A . (Y2(u_A) - P_A^T [1; u_A]) +
/// c_T . (Y2(u_T) - m_T), with u_A the unit vector from the anchor to the tag
/// (world frame, see Degree2Harmonics), P_A the anchor's
/// AnisotropyProjection, u_T the unit vector from the tag to the anchor in
/// the body frame B (the tag antenna is fixed in B) and m_T the anchor's
/// TagHarmonicMean.
template <typename T>
T AnisotropyBias(const Eigen::Matrix<T, 3, 1>& d_W, const T& d, const Eigen::Matrix3d& R_WB,
                 const AnisotropyProjection& P_A, const TagHarmonicMean& m_T,
                 const Eigen::Matrix<T, kAnisotropyTerms, 1>& c_A,
                 const Eigen::Matrix<T, kTagAnisotropyTerms, 1>& c_T) {
  const Eigen::Matrix<T, 3, 1> u_A = d_W / d;                              // anchor -> tag, W
  const Eigen::Matrix<T, 3, 1> u_T = -(R_WB.transpose().cast<T>() * u_A);  // tag -> anchor, B
  Eigen::Matrix<T, 4, 1> g;
  g << T(1), u_A.x(), u_A.y(), u_A.z();
  const Eigen::Matrix<T, kAnisotropyTerms, 1> f_A = Degree2Harmonics(u_A) - P_A.transpose().cast<T>() * g;
  return c_A.dot(f_A) + c_T.dot(Degree2Harmonics(u_T) - m_T.cast<T>());
}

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

/// RangeResidual with the direction-dependent antenna bias of AnisotropyBias:
/// rho = (1 + s) d + b_A + c_A . (Y2(u_A) - P_A^T [1; u_A]) + c_T . (Y2(u_T) - m_T).
class AnisotropicRangeResidual {
 public:
  AnisotropicRangeResidual(const Eigen::Vector3d& p_WB, const Eigen::Matrix3d& R_WB,
                           const Eigen::Vector3d& tag_offset_B, const AnisotropyProjection& P_A,
                           const TagHarmonicMean& m_T, double range, double sigma)
      : p_WB_(p_WB), R_WB_(R_WB), tag_offset_B_(tag_offset_B), P_A_(P_A), m_T_(m_T), range_(range), sigma_(sigma) {}

  /// As RangeResidual, plus @param c_A the anchor's coefficients [5] and
  /// @param c_T the tag's [5] (both [m]).
  template <typename T>
  bool operator()(const T* const p_WA_ptr, const T* const b_A, const T* const s, const T* const dtag_B_ptr,
                  const T* const c_A_ptr, const T* const c_T_ptr, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WA(p_WA_ptr);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> dtag_B(dtag_B_ptr);
    const Eigen::Map<const Eigen::Matrix<T, kAnisotropyTerms, 1>> c_A(c_A_ptr);
    const Eigen::Map<const Eigen::Matrix<T, kTagAnisotropyTerms, 1>> c_T(c_T_ptr);
    const Eigen::Matrix<T, 3, 1> p_WT = p_WB_.cast<T>() + R_WB_.cast<T>() * (tag_offset_B_.cast<T>() + dtag_B);
    const Eigen::Matrix<T, 3, 1> d_W = p_WT - p_WA;
    const T d = d_W.norm();
    const T b_dir = AnisotropyBias<T>(d_W, d, R_WB_, P_A_, m_T_, c_A, c_T);
    r[0] = (T(range_) - ((T(1) + s[0]) * d + b_A[0] + b_dir)) / T(sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& p_WB, const Eigen::Matrix3d& R_WB,
                                     const Eigen::Vector3d& tag_offset_B, const AnisotropyProjection& P_A,
                                     const TagHarmonicMean& m_T, double range, double sigma) {
    return new ceres::AutoDiffCostFunction<AnisotropicRangeResidual, 1, 3, 1, 1, 3, kAnisotropyTerms,
                                           kTagAnisotropyTerms>(
        new AnisotropicRangeResidual(p_WB, R_WB, tag_offset_B, P_A, m_T, range, sigma));
  }

 private:
  const Eigen::Vector3d p_WB_;
  const Eigen::Matrix3d R_WB_;
  const Eigen::Vector3d tag_offset_B_;
  const AnisotropyProjection P_A_;
  const TagHarmonicMean m_T_;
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
