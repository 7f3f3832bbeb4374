#include "quadsmc/calibration/jacobian_covariance.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include <ceres/crs_matrix.h>

#include <Eigen/Eigenvalues>

#include "quadsmc/calibration/robust_stats.h"

namespace quadsmc::calibration {
namespace {

// Adds weight * J^T J (lower triangle) to H, with J the Jacobian of the given
// residual blocks (rows) in the given parameter blocks (columns). Row by row
// from Ceres' sparse matrix, a bounded chunk of blocks at a time: memory of H
// and one chunk, whatever the length of the log (a dense J would be rows x dim
// doubles). The rows are added in the same order for any chunk size.
void AddInformation(ceres::Problem& problem, const std::vector<double*>& blocks,
                    const std::vector<ceres::ResidualBlockId>& ids, double weight, Eigen::MatrixXd* H) {
  constexpr std::size_t kChunk = 16384;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  for (std::size_t begin = 0; begin < ids.size(); begin += kChunk) {
    const auto first = ids.begin() + static_cast<std::ptrdiff_t>(begin);
    eo.residual_blocks.assign(first, first + static_cast<std::ptrdiff_t>(std::min(kChunk, ids.size() - begin)));
    ceres::CRSMatrix crs;
    double cost = 0.0;
    problem.Evaluate(eo, &cost, nullptr, nullptr, &crs);
    for (int r = 0; r < crs.num_rows; ++r) {
      for (int p = crs.rows[r]; p < crs.rows[r + 1]; ++p) {
        for (int q = crs.rows[r]; q < crs.rows[r + 1]; ++q) {
          const int i = crs.cols[p];
          const int j = crs.cols[q];
          if (i >= j) (*H)(i, j) += weight * crs.values[p] * crs.values[q];
        }
      }
    }
  }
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
    AddInformation(problem, blocks, all, 1.0, &H);
  } else {
    for (const auto& g : groups) {
      if (g.ids.empty()) continue;
      AddInformation(problem, blocks, g.ids, g.weight, &H);
    }
  }
  const Eigen::MatrixXd H_full = H.selfadjointView<Eigen::Lower>();
  return CovarianceFromInformation(H_full, std::move(out.offset));
}

JacobianCovariance CovarianceFromInformation(const Eigen::MatrixXd& H, std::map<const double*, int> offset) {
  JacobianCovariance out;
  out.offset = std::move(offset);
  const auto dim = H.rows();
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
