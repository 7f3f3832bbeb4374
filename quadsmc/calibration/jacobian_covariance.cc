#include "quadsmc/calibration/jacobian_covariance.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include <ceres/crs_matrix.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "quadsmc/calibration/robust_stats.h"

namespace quadsmc::calibration {
namespace {

// Calls `use` with the Jacobian (Ceres' sparse rows, columns in the order of
// `blocks`, robust loss applied) of the residual blocks `ids`, `chunk` blocks
// at a time: memory of one chunk, whatever the length of the log (a dense J
// would be rows x dim doubles). The rows come in the same order for any chunk.
template <typename Use>
void ForEachJacobianChunk(ceres::Problem& problem, const std::vector<double*>& blocks,
                          const std::vector<ceres::ResidualBlockId>& ids, std::size_t chunk, Use&& use) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  for (std::size_t begin = 0; begin < ids.size(); begin += chunk) {
    const auto first = ids.begin() + static_cast<std::ptrdiff_t>(begin);
    eo.residual_blocks.assign(first, first + static_cast<std::ptrdiff_t>(std::min(chunk, ids.size() - begin)));
    ceres::CRSMatrix crs;
    double cost = 0.0;
    problem.Evaluate(eo, &cost, nullptr, nullptr, &crs);
    use(crs);
  }
}

// Adds weight * J^T J (lower triangle) to H, with J the Jacobian of the given
// residual blocks (rows) in the given parameter blocks (columns).
void AddInformation(ceres::Problem& problem, const std::vector<double*>& blocks,
                    const std::vector<ceres::ResidualBlockId>& ids, double weight, Eigen::MatrixXd* H) {
  ForEachJacobianChunk(problem, blocks, ids, 16384, [&](const ceres::CRSMatrix& crs) {
    for (int r = 0; r < crs.num_rows; ++r) {
      for (int p = crs.rows[r]; p < crs.rows[r + 1]; ++p) {
        for (int q = crs.rows[r]; q < crs.rows[r + 1]; ++q) {
          const int i = crs.cols[p];
          const int j = crs.cols[q];
          if (i >= j) (*H)(i, j) += weight * crs.values[p] * crs.values[q];
        }
      }
    }
  });
}

// The information H = J^T J split into the nuisance parameters n (the first
// n_nuisance columns of J) and those of interest c (the rest): H_nn sparse
// (lower triangle), the coupling H_cn and H_cc (lower triangle) dense.
struct SplitInformation {
  int n_nuisance{};
  Eigen::SparseMatrix<double> H_nn;
  Eigen::MatrixXd H_cn;
  Eigen::MatrixXd H_cc;
  std::vector<Eigen::Triplet<double>> pending_nn;  // H_nn terms not yet summed into H_nn

  // Sums the pending terms into H_nn (duplicates add up).
  void Flush() {
    if (pending_nn.empty() || H_nn.rows() == 0) return;
    Eigen::SparseMatrix<double> chunk(H_nn.rows(), H_nn.cols());
    chunk.setFromTriplets(pending_nn.begin(), pending_nn.end());
    H_nn += chunk;
    pending_nn.clear();
  }
};

// Adds the products of every row of `crs` into `info`, each pair of a row's
// entries once (lower triangle). The nuisance terms wait in pending_nn, and
// are summed into H_nn when there are `flush` of them: memory of H and a
// bounded list, whatever the number of rows.
void AddRows(const ceres::CRSMatrix& crs, std::size_t flush, SplitInformation* info) {
  const int n = info->n_nuisance;
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int p = crs.rows[r]; p < crs.rows[r + 1]; ++p) {
      for (int q = crs.rows[r]; q < crs.rows[r + 1]; ++q) {
        const int i = crs.cols[p];
        const int j = crs.cols[q];
        if (i < j) continue;
        const double v = crs.values[p] * crs.values[q];
        if (j >= n) {
          info->H_cc(i - n, j - n) += v;
        } else if (i >= n) {
          info->H_cn(i - n, j) += v;
        } else {
          info->pending_nn.emplace_back(i, j, v);
        }
      }
    }
    if (info->pending_nn.size() >= flush) info->Flush();
  }
}

// The information of every residual block of `problem` in the columns of
// `ordered` (nuisance blocks first), a bounded chunk of residual blocks per
// Jacobian evaluation.
SplitInformation Information(ceres::Problem& problem, const std::vector<double*>& ordered, int n_nuisance,
                             int n_interest, const MarginalCovarianceOptions& options) {
  const std::size_t chunk = std::max<std::size_t>(1, options.residual_blocks_per_evaluation);
  SplitInformation info;
  info.n_nuisance = n_nuisance;
  info.H_nn.resize(n_nuisance, n_nuisance);
  info.H_cn = Eigen::MatrixXd::Zero(n_interest, n_nuisance);
  info.H_cc = Eigen::MatrixXd::Zero(n_interest, n_interest);
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  ForEachJacobianChunk(problem, ordered, ids, chunk,
                       [&](const ceres::CRSMatrix& crs) { AddRows(crs, options.pending_terms, &info); });
  info.Flush();
  return info;
}

}  // namespace

MarginalInformation MarginalInformationOf(ceres::Problem& problem, const std::vector<double*>& blocks,
                                          const MarginalCovarianceOptions& options) {
  // Columns: the free blocks not in `blocks` (nuisance), then the free ones of `blocks`.
  std::vector<double*> all;
  problem.GetParameterBlocks(&all);
  std::vector<double*> ordered;
  for (double* b : all) {
    if (!problem.IsParameterBlockConstant(b) && std::find(blocks.begin(), blocks.end(), b) == blocks.end())
      ordered.push_back(b);
  }
  int n_nuisance = 0;
  for (double* b : ordered) n_nuisance += problem.ParameterBlockTangentSize(b);
  MarginalInformation out;
  int n_interest = 0;
  for (double* b : blocks) {
    if (!problem.HasParameterBlock(b) || problem.IsParameterBlockConstant(b) || out.offset.count(b) > 0) continue;
    ordered.push_back(b);
    out.offset[b] = n_interest;
    n_interest += problem.ParameterBlockTangentSize(b);
  }
  const SplitInformation info = Information(problem, ordered, n_nuisance, n_interest, options);
  out.S = info.H_cc.selfadjointView<Eigen::Lower>();
  out.ok = true;
  if (n_nuisance > 0) {
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt(info.H_nn);
    const bool definite = ldlt.info() == Eigen::Success && ldlt.vectorD().minCoeff() > 1e-14 * ldlt.vectorD().maxCoeff();
    if (!definite) {
      out.ok = false;
      out.S = Eigen::MatrixXd::Constant(n_interest, n_interest, std::numeric_limits<double>::quiet_NaN());
      return out;
    }
    const Eigen::MatrixXd X = ldlt.solve(Eigen::MatrixXd(info.H_cn.transpose()));  // H_nn^-1 H_nc
    out.S -= info.H_cn * X;
    out.S = 0.5 * (out.S + out.S.transpose()).eval();  // symmetric to rounding
  }
  return out;
}

JacobianCovariance MarginalCovariance(ceres::Problem& problem, const std::vector<double*>& blocks,
                                      const MarginalCovarianceOptions& options) {
  MarginalInformation info = MarginalInformationOf(problem, blocks, options);
  if (!info.ok) {
    JacobianCovariance out;
    out.offset = std::move(info.offset);
    out.C = std::move(info.S);  // NaN
    return out;
  }
  return CovarianceFromInformation(info.S, std::move(info.offset));
}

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
