#include "quadsmc/calibration/jacobian_covariance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/crs_matrix.h>

#include <Eigen/Eigenvalues>

#include "quadsmc/calibration/robust_stats.h"

namespace quadsmc::calibration {
namespace {

// Dense J of the given residual blocks (rows) and parameter blocks (columns).
Eigen::MatrixXd Jacobian(ceres::Problem& problem, const std::vector<double*>& blocks,
                         const std::vector<ceres::ResidualBlockId>& ids) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.residual_blocks = ids;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  ceres::CRSMatrix crs;
  double cost = 0.0;
  problem.Evaluate(eo, &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  }
  return J;
}

}  // namespace

double JacobianCovariance::Sigma(const double* b, int k) const {
  const auto it = offset.find(b);
  return it == offset.end() ? 0.0 : std::sqrt(C(it->second + k, it->second + k));
}

JacobianCovariance ComputeJacobianCovariance(ceres::Problem& problem, const std::vector<double*>& blocks,
                                             const std::vector<ResidualGroup>& groups) {
  JacobianCovariance out;
  int dim = 0;
  for (double* b : blocks) {
    out.offset[b] = dim;
    dim += problem.ParameterBlockSize(b);
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  if (groups.empty()) {
    std::vector<ceres::ResidualBlockId> all;
    problem.GetResidualBlocks(&all);
    const Eigen::MatrixXd J = Jacobian(problem, blocks, all);
    H.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
  } else {
    for (const auto& g : groups) {
      if (g.ids.empty()) continue;
      const Eigen::MatrixXd J = Jacobian(problem, blocks, g.ids);
      H.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose(), g.weight);
    }
  }
  H = H.selfadjointView<Eigen::Lower>();
  out.C = Eigen::MatrixXd::Constant(dim, dim, std::numeric_limits<double>::quiet_NaN());
  if (dim == 0) {
    out.ok = true;
    return out;
  }
  // Symmetric eigendecomposition: the information matrix is symmetric
  // positive semi-definite, and its spectrum is the rank test.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
  if (es.info() != Eigen::Success) return out;
  const Eigen::VectorXd& ev = es.eigenvalues();  // ascending
  if (!(ev[dim - 1] > 0.0) || ev[0] < 1e-14 * ev[dim - 1]) return out;
  out.C = es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  out.ok = true;
  return out;
}

double IntegratedAutocorrelationTime(const std::vector<double>& series) {
  const int n = static_cast<int>(series.size());
  if (n < 4) return 1.0;
  const ResidualStats s = Summarise(series);
  const double clip = 3.0 * std::max(s.robust_sigma, 1e-12);
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[i] = std::clamp(series[i] - s.median, -clip, clip);
  double mean = 0.0;
  for (double v : x) mean += v / n;
  double c0 = 0.0;
  for (double& v : x) {
    v -= mean;
    c0 += v * v;
  }
  if (!(c0 > 0.0)) return 1.0;
  double tau = 1.0;
  // Lags up to n / 2, and at most kMaxLag (bounds the cost on long series;
  // a correlation still positive that far would already make n / tau small).
  constexpr int kMaxLag = 4096;
  for (int k = 1; k < std::min(n / 2, kMaxLag); ++k) {
    double ck = 0.0;
    for (int i = 0; i + k < n; ++i) ck += x[i] * x[i + k];
    const double rho = ck / c0;
    if (rho <= 0.0) break;
    tau += 2.0 * rho;
  }
  return std::max(1.0, tau);
}

}  // namespace quadsmc::calibration
