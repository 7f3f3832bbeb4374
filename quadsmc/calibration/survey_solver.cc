#include "quadsmc/calibration/survey_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Cholesky>

namespace quadsmc::calibration {
namespace {

// d Y2 / d u (5 x 3) of Degree2Harmonics, u not renormalised (the caller
// projects onto the tangent plane of the unit sphere).
Eigen::Matrix<double, kAnisotropyTerms, 3> Degree2HarmonicsGradient(const Eigen::Vector3d& u) {
  const double k15 = 3.872983346207417;  // sqrt(15)
  const double k5 = 2.23606797749979;    // sqrt(5)
  Eigen::Matrix<double, kAnisotropyTerms, 3> D;
  D << k15 * u.y(), k15 * u.x(), 0.0,  //
      0.0, k15 * u.z(), k15 * u.y(),   //
      0.0, 0.0, 3.0 * k5 * u.z(),      //
      k15 * u.z(), 0.0, k15 * u.x(),   //
      k15 * u.x(), -k15 * u.y(), 0.0;
  return D;
}

void Push(RangeRow& row, int col, double J) {
  if (col < 0) return;
  row.col[row.n] = col;
  row.J[row.n] = J;
  ++row.n;
}

}  // namespace

double PredictRange(const SurveyParameters& x, BiasModel bias, const Eigen::Vector3d& tag_offset_B,
                    const RangeObservation& o) {
  const Eigen::Matrix3d R_WB = o.R_WB();
  const Eigen::Vector3d p_WT = o.p_WB + R_WB * (tag_offset_B + x.dtag_B);
  const double b = bias == BiasModel::kShared ? x.bias[0] : x.bias[o.anchor];
  const Eigen::Vector3d d_W = p_WT - x.p_WA[o.anchor];
  const double d = d_W.norm();
  return (1.0 + x.scale) * d + b +
         AnisotropyBias<double>(d_W, d, R_WB, x.P_A[o.anchor], x.m_T[o.anchor], x.c_A[o.anchor], x.c_T);
}

void NormalAccumulator::Add(int slot, const RangeRow& row, double w) {
  Slot& s = slots_[slot];
  if (s.n < 0) {
    s.n = row.n;
    s.col = row.col;
  } else if (s.n != row.n || s.col[0] != row.col[0]) {
    throw std::logic_error("NormalAccumulator: rows of one slot with different columns");
  }
  // Lower triangle, column by column (contiguous in the column-major slot).
  for (int q = 0; q < row.n; ++q) {
    const double wJq = w * row.J[q];
    s.g[q] += wJq * row.r;
    for (int p = q; p < row.n; ++p) s.H(p, q) += wJq * row.J[p];
  }
}

void NormalAccumulator::AddSlotTo(int slot, Eigen::MatrixXd& H, Eigen::VectorXd& g) const {
  const Slot& s = slots_[slot];
  // Columns of a row are ascending (SurveyProblem::Row), so (p >= q) lands in
  // the lower triangle of H.
  for (int q = 0; q < s.n; ++q) {
    g[s.col[q]] += s.g[q];
    for (int p = q; p < s.n; ++p) H(s.col[p], s.col[q]) += s.H(p, q);
  }
}

void NormalAccumulator::AddTo(Eigen::MatrixXd& H, Eigen::VectorXd& g) const {
  for (int k = 0; k < static_cast<int>(slots_.size()); ++k) AddSlotTo(k, H, g);
}

SurveyProblem::SurveyProblem(const io::FlightLog& log, const SurveyOptions& opt,
                             const std::vector<RangeObservation>& obs, double sigma)
    : log_(log), obs_(obs), opt_(opt), sigma_(sigma) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  std::vector<int> n_ranges(n_anchors, 0);
  for (const auto& o : obs) ++n_ranges[o.anchor];
  anchor_col_.assign(n_anchors, -1);
  bias_col_.assign(n_anchors, -1);
  c_A_col_.assign(n_anchors, -1);
  for (int a = 0; a < n_anchors; ++a) {
    if (n_ranges[a] > 0 && log.anchors[a].sigma_m > 0.0) {
      anchor_col_[a] = dim_;
      dim_ += 3;
    }
  }
  if (opt.bias == BiasModel::kShared && !obs.empty()) bias_col_[0] = dim_++;
  if (opt.bias == BiasModel::kPerAnchor) {
    for (int a = 0; a < n_anchors; ++a) {
      if (n_ranges[a] > 0) bias_col_[a] = dim_++;
    }
  }
  if (opt.estimate_scale) scale_col_ = dim_++;
  if (opt.estimate_tag_offset) {
    dtag_col_ = dim_;
    dim_ += 3;
  }
  if (opt.estimate_anisotropy && opt.anisotropy_anchor_field) {
    for (int a = 0; a < n_anchors; ++a) {
      if (n_ranges[a] == 0) continue;
      c_A_col_[a] = dim_;
      dim_ += kAnisotropyTerms;
    }
  }
  if (opt.estimate_anisotropy) {
    c_T_col_ = dim_;
    dim_ += kTagAnisotropyTerms;
  }
}

RangeRow SurveyProblem::Row(const SurveyParameters& x, const RangeObservation& o) const {
  const int a = o.anchor;
  const int ib = opt_.bias == BiasModel::kShared ? 0 : a;
  const Eigen::Matrix3d R_WB = o.R_WB();
  const Eigen::Vector3d p_WT = o.p_WB + R_WB * (log_.meta.tag_offset_B_m + x.dtag_B);
  const Eigen::Vector3d d_W = p_WT - x.p_WA[a];
  const double d = d_W.norm();
  const Eigen::Vector3d u = d_W / d;  // anchor -> tag, W
  double m = (1.0 + x.scale) * d + x.bias[ib];
  // G = d m / d d_W.
  Eigen::Vector3d G = (1.0 + x.scale) * u;
  Eigen::Matrix<double, kAnisotropyTerms, 1> f_A = Eigen::Matrix<double, kAnisotropyTerms, 1>::Zero();
  Eigen::Matrix<double, kTagAnisotropyTerms, 1> f_T = Eigen::Matrix<double, kTagAnisotropyTerms, 1>::Zero();
  if (opt_.estimate_anisotropy) {
    const Eigen::Vector3d u_T = -(R_WB.transpose() * u);  // tag -> anchor, B
    const AnisotropyProjection& P = x.P_A[a];
    Eigen::Vector4d g4;
    g4 << 1.0, u;
    f_A = Degree2Harmonics<double>(u) - P.transpose() * g4;
    f_T = Degree2Harmonics<double>(u_T) - x.m_T[a];
    m += x.c_A[a].dot(f_A) + x.c_T.dot(f_T);
    // Gradient of the direction bias in u, then through u = d_W / |d_W|.
    const Eigen::Matrix<double, kAnisotropyTerms, 3> Df_A = Degree2HarmonicsGradient(u) - P.bottomRows<3>().transpose();
    const Eigen::Vector3d grad_u =
        Df_A.transpose() * x.c_A[a] - R_WB * (Degree2HarmonicsGradient(u_T).transpose() * x.c_T);
    G += (grad_u - u * u.dot(grad_u)) / d;
  }
  RangeRow row;
  const double inv_s = 1.0 / sigma_;
  row.r = (o.range_m - m) * inv_s;
  if (anchor_col_[a] >= 0) {
    for (int k = 0; k < 3; ++k) Push(row, anchor_col_[a] + k, G[k] * inv_s);
  }
  Push(row, bias_col_[ib], -inv_s);
  Push(row, scale_col_, -d * inv_s);
  if (dtag_col_ >= 0) {
    const Eigen::Vector3d J_dtag = -(R_WB.transpose() * G) * inv_s;
    for (int k = 0; k < 3; ++k) Push(row, dtag_col_ + k, J_dtag[k]);
  }
  if (c_A_col_[a] >= 0) {
    for (int k = 0; k < kAnisotropyTerms; ++k) Push(row, c_A_col_[a] + k, -f_A[k] * inv_s);
  }
  if (c_T_col_ >= 0) {
    for (int k = 0; k < kTagAnisotropyTerms; ++k) Push(row, c_T_col_ + k, -f_T[k] * inv_s);
  }
  return row;
}

double SurveyProblem::RobustWeight(double r) const {
  const double k = opt_.loss_scale_sigmas;
  const double a = std::abs(r);
  if (opt_.loss == RobustLoss::kHuber) return a <= k ? 1.0 : k / a;
  if (opt_.loss == RobustLoss::kCauchy) return 1.0 / (1.0 + (r * r) / (k * k));
  return 1.0;
}

double SurveyProblem::RobustCost(double r) const {
  return calibration::RobustCost(opt_.loss, opt_.loss_scale_sigmas, r);
}

void SurveyProblem::AddPriors(const SurveyParameters& x, double* cost, Eigen::MatrixXd* H, Eigen::VectorXd* g) const {
  // One linear prior (x_k - mean) / sigma on `n` consecutive free columns.
  const auto prior = [&](int col, const double* value, int n, const double* mean, double sigma) {
    if (col < 0 || sigma <= 0.0) return;
    for (int k = 0; k < n; ++k) {
      const double r = (value[k] - (mean ? mean[k] : 0.0)) / sigma;
      if (cost) *cost += 0.5 * r * r;
      if (H) (*H)(col + k, col + k) += 1.0 / (sigma * sigma);
      if (g) (*g)[col + k] += r / sigma;
    }
  };
  const int n_anchors = static_cast<int>(log_.anchors.size());
  if (opt_.anchor_prior_sigma_scale > 0.0) {
    for (int a = 0; a < n_anchors; ++a) {
      prior(anchor_col_[a], x.p_WA[a].data(), 3, log_.anchors[a].p_WA.data(),
            log_.anchors[a].sigma_m * opt_.anchor_prior_sigma_scale);
    }
  }
  for (int a = 0; a < n_anchors; ++a) prior(bias_col_[a], &x.bias[a], 1, nullptr, opt_.bias_prior_sigma_m);
  prior(scale_col_, &x.scale, 1, nullptr, opt_.scale_prior_sigma);
  prior(dtag_col_, x.dtag_B.data(), 3, nullptr, opt_.tag_offset_prior_sigma_m);
  for (int a = 0; a < n_anchors; ++a) {
    prior(c_A_col_[a], x.c_A[a].data(), kAnisotropyTerms, nullptr, opt_.anisotropy_prior_sigma_m);
  }
  prior(c_T_col_, x.c_T.data(), kTagAnisotropyTerms, nullptr, opt_.anisotropy_prior_sigma_m);
}

void SurveyProblem::Step(const Eigen::VectorXd& dx, SurveyParameters& x) const {
  const int n_anchors = static_cast<int>(log_.anchors.size());
  for (int a = 0; a < n_anchors; ++a) {
    if (anchor_col_[a] >= 0) x.p_WA[a] += dx.segment<3>(anchor_col_[a]);
    if (bias_col_[a] >= 0) x.bias[a] += dx[bias_col_[a]];
    if (c_A_col_[a] >= 0) x.c_A[a] += dx.segment<kAnisotropyTerms>(c_A_col_[a]);
  }
  if (scale_col_ >= 0) x.scale += dx[scale_col_];
  if (dtag_col_ >= 0) x.dtag_B += dx.segment<3>(dtag_col_);
  if (c_T_col_ >= 0) x.c_T += dx.segment<kTagAnisotropyTerms>(c_T_col_);
}

std::vector<std::pair<const double*, int>> SurveyProblem::FreeBlocks(const SurveyParameters& x) const {
  std::vector<std::pair<const double*, int>> blocks;
  const int n_anchors = static_cast<int>(log_.anchors.size());
  for (int a = 0; a < n_anchors; ++a) {
    if (anchor_col_[a] >= 0) blocks.emplace_back(x.p_WA[a].data(), anchor_col_[a]);
  }
  for (int a = 0; a < n_anchors; ++a) {
    if (bias_col_[a] >= 0) blocks.emplace_back(&x.bias[a], bias_col_[a]);
  }
  if (scale_col_ >= 0) blocks.emplace_back(&x.scale, scale_col_);
  if (dtag_col_ >= 0) blocks.emplace_back(x.dtag_B.data(), dtag_col_);
  for (int a = 0; a < n_anchors; ++a) {
    if (c_A_col_[a] >= 0) blocks.emplace_back(x.c_A[a].data(), c_A_col_[a]);
  }
  if (c_T_col_ >= 0) blocks.emplace_back(x.c_T.data(), c_T_col_);
  return blocks;
}

double SurveyProblem::FreeNorm(const SurveyParameters& x) const {
  double sq = 0.0;
  const auto add = [&](int col, const double* v, int n) {
    if (col < 0) return;
    for (int k = 0; k < n; ++k) sq += v[k] * v[k];
  };
  const int n_anchors = static_cast<int>(log_.anchors.size());
  for (int a = 0; a < n_anchors; ++a) {
    add(anchor_col_[a], x.p_WA[a].data(), 3);
    add(bias_col_[a], &x.bias[a], 1);
    add(c_A_col_[a], x.c_A[a].data(), kAnisotropyTerms);
  }
  add(scale_col_, &x.scale, 1);
  add(dtag_col_, x.dtag_B.data(), 3);
  add(c_T_col_, x.c_T.data(), kTagAnisotropyTerms);
  return std::sqrt(sq);
}

SurveyProblem::Normal SurveyProblem::Accumulate(const SurveyParameters& x) const {
  Normal n{0.0, Eigen::MatrixXd::Zero(dim_, dim_), Eigen::VectorXd::Zero(dim_)};
  NormalAccumulator acc(static_cast<int>(log_.anchors.size()));
  for (const auto& o : obs_) {
    const RangeRow row = Row(x, o);
    n.cost += RobustCost(row.r);
    acc.Add(o.anchor, row, RobustWeight(row.r));
  }
  acc.AddTo(n.H, n.g);
  AddPriors(x, &n.cost, &n.H, &n.g);
  n.H = n.H.selfadjointView<Eigen::Lower>();
  return n;
}

SolveOutcome SurveyProblem::Solve(SurveyParameters& x, int max_iterations) const {
  // Levenberg-Marquardt with IRLS weights (for Huber and Cauchy the
  // Gauss-Newton matrix of the robust cost, as Ceres forms it), damping
  // mu * diag(H) adapted by the gain ratio (Nielsen's rule).
  constexpr double kFunctionTolerance = 1e-10, kParameterTolerance = 1e-10, kGradientTolerance = 1e-10;
  SolveOutcome out;
  Normal cur = Accumulate(x);
  const double cost0 = cur.cost;
  double mu = 1e-4, nu = 2.0;
  std::string termination = "NO_CONVERGENCE (max iterations)";
  bool done = dim_ == 0;
  if (done) termination = "CONVERGENCE (nothing to estimate)";
  while (!done && out.iterations < max_iterations) {
    if (cur.g.lpNorm<Eigen::Infinity>() <= kGradientTolerance) {
      termination = "CONVERGENCE (gradient)";
      break;
    }
    ++out.iterations;
    Eigen::MatrixXd A = cur.H;
    A.diagonal() += mu * cur.H.diagonal().cwiseMax(1e-6);
    const Eigen::VectorXd dx = A.ldlt().solve(-cur.g);
    if (!dx.allFinite()) {
      termination = "FAILURE (singular step)";
      break;
    }
    if (dx.norm() <= kParameterTolerance * (FreeNorm(x) + kParameterTolerance)) {
      termination = "CONVERGENCE (parameter step)";
      break;
    }
    SurveyParameters x_try = x;
    Step(dx, x_try);
    Normal next = Accumulate(x_try);
    const double predicted = -(cur.g.dot(dx) + 0.5 * dx.dot(cur.H * dx));
    const double actual = cur.cost - next.cost;
    if (std::isfinite(next.cost) && actual > 0.0) {
      const double rho = predicted > 0.0 ? actual / predicted : 1.0;
      mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2.0;
      x = std::move(x_try);
      const double relative = actual / std::max(cur.cost, std::numeric_limits<double>::min());
      cur = std::move(next);
      if (relative < kFunctionTolerance) {
        termination = "CONVERGENCE (function)";
        done = true;
      }
    } else {
      mu *= nu;
      nu *= 2.0;
      if (mu > 1e16) {
        termination = "CONVERGENCE (no further decrease)";
        done = true;
      }
    }
  }
  std::ostringstream s;
  s << "Levenberg-Marquardt on the normal equations, " << dim_ << " parameters, " << obs_.size()
    << " ranges: " << out.iterations << " iterations, cost " << cost0 << " -> " << cur.cost << ", " << termination;
  out.summary = s.str();
  out.usable = std::isfinite(cur.cost) && termination.rfind("FAILURE", 0) != 0;
  return out;
}

}  // namespace quadsmc::calibration
