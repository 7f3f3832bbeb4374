// Covariance of a solved Ceres problem from its Jacobian, with our own Eigen
// decomposition (no ceres::Covariance), and the effective-sample-size factor
// that accounts for time-correlated residuals. See docs/calibration.md,
// "Uncertainty".
#pragma once

#include <cstddef>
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

/// The joint covariance of the parameter `blocks` with every other free
/// parameter block of the problem marginalised (a trajectory's keyframes, say):
/// the inverse of the Schur complement H_cc - H_cn H_nn^-1 H_nc of the
/// information H = J^T J (whitened residuals, robust loss applied, tangent
/// space of each block's manifold) onto `blocks`. H_nn is kept sparse and
/// factored by a sparse LDL^T, so memory is that of H (not of J): a long
/// log's millions of residuals cost time, not memory. Blocks held constant
/// stay fixed. Rank deficient (ok false, C NaN) when H_nn is not positive
/// definite to 1e-14 of its largest pivot, or the Schur complement fails
/// CovarianceFromInformation's test. docs/calibration.md, "Marginal covariance".
/// How MarginalCovariance bounds its working memory; the result does not
/// depend on these beyond rounding (the order of some sums changes).
struct MarginalCovarianceOptions {
  std::size_t residual_blocks_per_evaluation{16384};  ///< residual blocks per Jacobian evaluation
  std::size_t pending_terms{std::size_t{1} << 19};     ///< H_nn products held before they are summed (16 B each)
};
JacobianCovariance MarginalCovariance(ceres::Problem& problem, const std::vector<double*>& blocks,
                                      const MarginalCovarianceOptions& options = {});

/// The information S = H_cc - H_cn H_nn^-1 H_nc that MarginalCovariance inverts:
/// what the problem's residuals say about `blocks` with everything else
/// marginalised (ok false, S NaN, when H_nn is not positive definite).
struct MarginalInformation {
  bool ok{};
  Eigen::MatrixXd S;                    ///< in the order of `blocks` (tangent space)
  std::map<const double*, int> offset;  ///< first row of each block in S
};
MarginalInformation MarginalInformationOf(ceres::Problem& problem, const std::vector<double*>& blocks,
                                          const MarginalCovarianceOptions& options = {});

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
