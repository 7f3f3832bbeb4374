// Covariance of a solved Ceres problem from its Jacobian, with our own Eigen
// decomposition (no ceres::Covariance), and the effective-sample-size factor
// that accounts for time-correlated residuals. See docs/calibration.md,
// "Uncertainty".
#pragma once

#include <map>
#include <vector>

#include <ceres/problem.h>

#include <Eigen/Core>

namespace quadsmc::calibration {

/// A set of residual blocks whose information is scaled by `weight` (1 /
/// the integrated autocorrelation time of their residuals).
struct ResidualGroup {
  std::vector<ceres::ResidualBlockId> ids;
  double weight{1.0};
};

struct JacobianCovariance {
  bool ok{};                            ///< false: J^T J rank deficient (C is then NaN)
  Eigen::MatrixXd C;                    ///< joint covariance of `blocks`, in their order
  std::map<const double*, int> offset;  ///< first row of each block in C
  /// 1-sigma of entry k of block b; 0 for a block not in the covariance.
  double Sigma(const double* b, int k) const;
};

/// C = (sum_g w_g J_g^T J_g)^-1 over the parameter `blocks` (all other blocks
/// held at their values), J the Jacobian of the whitened residuals with the
/// robust loss applied (as the solver saw them) at the current values.
/// `groups` empty: every residual block, weight 1. Rank deficient when the
/// smallest eigenvalue of the information is below 1e-14 of the largest.
JacobianCovariance ComputeJacobianCovariance(ceres::Problem& problem, const std::vector<double*>& blocks,
                                             const std::vector<ResidualGroup>& groups = {});

/// C = H^-1 for a symmetric information matrix H (full, not one triangle),
/// with `offset` the first row of each block; rank deficient (ok false, C
/// NaN) when the smallest eigenvalue is below 1e-14 of the largest.
JacobianCovariance CovarianceFromInformation(const Eigen::MatrixXd& H, std::map<const double*, int> offset);

/// Integrated autocorrelation time tau = 1 + 2 sum_k rho_k of a residual
/// series in time order (rho_k summed up to the first lag where it drops to
/// or below 0, at most 4096 lags; residuals clipped at 3 robust sigmas so single outliers do not
/// dominate). tau >= 1; n / tau is the effective number of independent samples.
double IntegratedAutocorrelationTime(const std::vector<double>& series);

}  // namespace quadsmc::calibration
