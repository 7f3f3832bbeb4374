#include "quadsmc/calibration/survey_calibration.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <Eigen/SVD>

#include "quadsmc/calibration/jacobian_covariance.h"
#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/calibration/survey_report.h"
#include "quadsmc/calibration/survey_solver.h"
#include "quadsmc/calibration/truth_interpolation.h"

namespace quadsmc::calibration {
namespace {

using Observation = RangeObservation;
using Parameters = SurveyParameters;

// Each anchor's AnisotropyProjection over the directions it saw the tag
// from, at the prior anchor positions and the logged lever arm.
std::vector<AnisotropyProjection> AnisotropyProjections(const io::FlightLog& log, const std::vector<Observation>& obs) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  using Mat49 = Eigen::Matrix<double, 4, 4 + kAnisotropyTerms>;
  std::vector<Eigen::Matrix<double, 4 + kAnisotropyTerms, 4 + kAnisotropyTerms>> M(
      n_anchors, Eigen::Matrix<double, 4 + kAnisotropyTerms, 4 + kAnisotropyTerms>::Zero());
  for (const auto& o : obs) {
    const Eigen::Vector3d u = (o.p_WB + o.q_WB * log.meta.tag_offset_B_m - log.anchors[o.anchor].p_WA).normalized();
    Eigen::Matrix<double, 4 + kAnisotropyTerms, 1> v;
    v << 1.0, u, Degree2Harmonics<double>(u);
    M[o.anchor] += v * v.transpose();
  }
  std::vector<AnisotropyProjection> P(n_anchors, AnisotropyProjection::Zero());
  for (int a = 0; a < n_anchors; ++a) {
    const Mat49 top = M[a].topRows<4>();
    const Eigen::Matrix4d GtG = top.leftCols<4>();
    if (GtG(0, 0) < 4.0) continue;  // too few ranges: the field is left unprojected (and at its prior)
    // A tiny ridge: the directions of one anchor can lie near a plane or a line.
    P[a] = (GtG + 1e-9 * GtG.trace() * Eigen::Matrix4d::Identity()).ldlt().solve(top.rightCols<kAnisotropyTerms>());
  }
  return P;
}

// Each anchor's TagHarmonicMean over its ranges, at the prior anchor
// positions and the logged lever arm (fixed, like the projections: part of
// the model's definition).
std::vector<TagHarmonicMean> TagHarmonicMeans(const io::FlightLog& log, const std::vector<Observation>& obs) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  std::vector<TagHarmonicMean> m(n_anchors, TagHarmonicMean::Zero());
  std::vector<int> n(n_anchors, 0);
  for (const auto& o : obs) {
    const Eigen::Matrix3d R_WB = o.R_WB();
    const Eigen::Vector3d u_A = (o.p_WB + R_WB * log.meta.tag_offset_B_m - log.anchors[o.anchor].p_WA).normalized();
    m[o.anchor] += Degree2Harmonics<double>(Eigen::Vector3d(-(R_WB.transpose() * u_A)));
    ++n[o.anchor];
  }
  for (int a = 0; a < n_anchors; ++a) {
    if (n[a] > 0) m[a] /= static_cast<double>(n[a]);
  }
  return m;
}

double* BiasBlock(Parameters& x, BiasModel m, int anchor) {
  return m == BiasModel::kShared ? &x.bias[0] : &x.bias[anchor];
}

double Predict(const Parameters& x, BiasModel m, const Eigen::Vector3d& tag_offset_B, const Observation& o) {
  return PredictRange(x, m, tag_offset_B, o);
}

std::vector<double> Residuals(const Parameters& x, BiasModel m, const Eigen::Vector3d& tag_offset_B,
                              const std::vector<Observation>& obs) {
  std::vector<double> e(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) e[i] = obs[i].range_m - Predict(x, m, tag_offset_B, obs[i]);
  return e;
}

std::vector<int> Histogram(const std::vector<double>& e) {
  std::vector<int> h(kHistEdges.size() + 1, 0);
  for (double v : e) {
    std::size_t k = 0;
    while (k < kHistEdges.size() && v >= kHistEdges[k]) ++k;
    ++h[k];
  }
  return h;
}

// Held-out residuals of every fold by a linearised refit: from the full-data
// optimum x*, the Gauss-Newton step of the problem without fold f,
//   dx_f = -(H - H_f)^-1 (g - g_f),   H = sum w_i J_i^T J_i,  g = sum w_i J_i^T r_i
// (priors included in H and g with weight 1), and the held-out residual
// e_i = sigma (r_i + J_i dx_f). Exact for a linear model with fixed IRLS
// weights; the candidates here are near-linear within a fold's pull (the
// step is a few sigma / sqrt(n) at most), so one step replaces a refit.
// The rows are evaluated twice (accumulate, then predict) rather than
// stored: memory of k_folds normal matrices, not of the ranges.
std::vector<double> LeaveFoldOutResiduals(const SurveyProblem& problem, const Parameters& x,
                                          const std::vector<Observation>& obs, const std::vector<int>& fold,
                                          int k_folds) {
  const int dim = problem.Dim();
  std::vector<Eigen::MatrixXd> H_fold(k_folds, Eigen::MatrixXd::Zero(dim, dim));
  std::vector<Eigen::VectorXd> g_fold(k_folds, Eigen::VectorXd::Zero(dim));
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  problem.AddPriors(x, nullptr, &H, &g);
  const int n_anchors = static_cast<int>(x.p_WA.size());
  NormalAccumulator acc(k_folds * n_anchors);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const RangeRow row = problem.Row(x, obs[i]);
    acc.Add(fold[i] * n_anchors + obs[i].anchor, row, problem.RobustWeight(row.r));
  }
  for (int f = 0; f < k_folds; ++f) {
    for (int a = 0; a < n_anchors; ++a) acc.AddSlotTo(f * n_anchors + a, H_fold[f], g_fold[f]);
    H_fold[f] = H_fold[f].selfadjointView<Eigen::Lower>();
    H += H_fold[f];
    g += g_fold[f];
  }
  std::vector<Eigen::VectorXd> dx(k_folds);
  for (int f = 0; f < k_folds; ++f) {
    // A tiny ridge keeps a block the remaining folds do not see (e.g. an
    // anchor heard only in fold f, without a prior) at its full-data value.
    const Eigen::MatrixXd Ht = H - H_fold[f] + 1e-9 * H.diagonal().cwiseMax(1e-12).asDiagonal().toDenseMatrix();
    dx[f] = -Ht.ldlt().solve(g - g_fold[f]);
  }
  std::vector<double> e_out(obs.size(), 0.0);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const RangeRow row = problem.Row(x, obs[i]);
    double ri = row.r;
    for (int p = 0; p < row.n; ++p) ri += row.J[p] * dx[fold[i]][row.col[p]];
    e_out[i] = problem.Sigma() * ri;
  }
  return e_out;
}

// Fold of each range: 2 k time blocks, block b in fold b mod k (each fold
// holds two separate stretches of the path).
std::vector<int> FoldOfEachRange(const io::FlightLog& log, const std::vector<Observation>& obs, int k_folds) {
  const double t0 = log.uwb[obs.front().uwb_row].t_s, t1 = log.uwb[obs.back().uwb_row].t_s;
  const double span = std::max(t1 - t0, 1e-9);
  std::vector<int> fold(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int block =
        std::min(2 * k_folds - 1, static_cast<int>(2 * k_folds * (log.uwb[obs[i].uwb_row].t_s - t0) / span));
    fold[i] = block % k_folds;
  }
  return fold;
}

// The range sigma of every candidate's fit: the user's, or with an estimated
// sigma the spread of the richest candidate after one solve at the prior's
// spread (the noise level the data allow; a poorer model then meets a
// tighter robust loss, which only makes its fit more robust). x_rich: that
// solution (x0 when the sigma is given), the start of every candidate's fit
// (nearer than the priors: fewer iterations, the same optimum).
double CommonRangeSigma(const io::FlightLog& log, const SurveyOptions& opt, const std::vector<Observation>& obs,
                        double sigma_prior, const SurveyModelScore& richest, Parameters& x_rich) {
  if (opt.range_sigma_m > 0.0) return opt.range_sigma_m;
  SurveyOptions rich = opt;
  rich.bias = richest.bias;
  rich.estimate_tag_offset = richest.tag_offset;
  rich.estimate_anisotropy = richest.anisotropy;
  SurveyProblem(log, rich, obs, sigma_prior).Solve(x_rich, opt.max_iterations);
  return std::max(Summarise(Residuals(x_rich, rich.bias, log.meta.tag_offset_B_m, obs)).robust_sigma, 1e-3);
}

// Candidate c's start: the richest solution with the blocks c does not
// estimate at their fixed values (bias 0 or the mean bias, no tag offset
// correction, no anisotropy).
Parameters StartOf(const Parameters& x_rich, const SurveyModelScore& c) {
  Parameters x = x_rich;
  double mean_bias = 0.0;
  for (const double b : x.bias) mean_bias += b / static_cast<double>(x.bias.size());
  if (c.bias == BiasModel::kNone) std::fill(x.bias.begin(), x.bias.end(), 0.0);  // held constant there
  if (c.bias == BiasModel::kShared) x.bias[0] = mean_bias;
  if (!c.tag_offset) x.dtag_B.setZero();  // held constant there
  if (!c.anisotropy) {
    for (auto& ca : x.c_A) ca.setZero();
    x.c_T.setZero();
  }
  return x;
}

// Fits candidate c from x at the common sigma, sets its range_sigma and
// cv_loss, and returns the Huber loss of each held-out range residual.
std::vector<double> HeldOutLosses(const io::FlightLog& log, const SurveyOptions& opt,
                                  const std::vector<Observation>& obs, const std::vector<int>& fold, int k_folds,
                                  double sigma, Parameters x, SurveyModelScore& c) {
  SurveyOptions oc = opt;
  oc.bias = c.bias;
  oc.estimate_tag_offset = c.tag_offset;
  oc.estimate_anisotropy = c.anisotropy;
  const SurveyProblem problem(log, oc, obs, sigma);
  problem.Solve(x, opt.max_iterations);
  c.range_sigma_m = Summarise(Residuals(x, oc.bias, log.meta.tag_offset_B_m, obs)).robust_sigma;
  const std::vector<double> e = LeaveFoldOutResiduals(problem, x, obs, fold, k_folds);
  std::vector<double> loss(obs.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    sum += loss[i] = RobustCost(RobustLoss::kHuber, opt.loss_scale_sigmas, e[i] / sigma);
  }
  c.cv_loss = sum / static_cast<double>(obs.size());
  return loss;
}

// Each candidate's excess loss over the best and its standard error from the
// paired per-range differences, with their effective number n / tau (tau the
// integrated autocorrelation time of the difference series in time order:
// neighbouring ranges share their unmodelled errors and count as fewer
// independent ones). Returns the best candidate.
std::size_t ScoreExcesses(const std::vector<std::vector<double>>& loss, std::vector<SurveyModelScore>& cand) {
  std::size_t best = 0;
  for (std::size_t c = 1; c < cand.size(); ++c) {
    if (cand[c].cv_loss < cand[best].cv_loss) best = c;
  }
  const std::size_t n_obs = loss[best].size();
  const double n = static_cast<double>(n_obs);
  for (std::size_t c = 0; c < cand.size(); ++c) {
    cand[c].cv_loss_excess = cand[c].cv_loss - cand[best].cv_loss;
    if (c == best) continue;
    std::vector<double> d(n_obs);
    double sq = 0.0;
    for (std::size_t i = 0; i < n_obs; ++i) {
      d[i] = loss[c][i] - loss[best][i];
      sq += std::pow(d[i] - cand[c].cv_loss_excess, 2);
    }
    const double tau = IntegratedAutocorrelationTime(d);
    cand[c].cv_loss_excess_se = std::sqrt(sq / (n - 1.0) * tau / n);
  }
  return best;
}

// The simplest candidate that the best does not beat at 99 % (one-sided):
// candidates are in order of preference, the first that qualifies.
std::size_t ChooseSimplest(const std::vector<SurveyModelScore>& cand, std::size_t best) {
  constexpr double kZ99 = 2.326;
  for (std::size_t c = 0; c < cand.size(); ++c) {
    if (cand[c].cv_loss_excess <= kZ99 * cand[c].cv_loss_excess_se) return c;
  }
  return best;
}

// Scores every candidate by blocked cross-validation and marks the chosen
// one: the simplest that the best does not beat significantly, i.e. whose
// excess held-out loss over the best is within 2.326 standard errors (a
// one-sided test at 99 %). Extra parameters must earn their place on ranges
// the fit has not seen, and by a margin that time-correlated residuals
// (which make neighbouring ranges agree) cannot fake.
std::vector<SurveyModelScore> SelectModel(const io::FlightLog& log, const SurveyOptions& opt,
                                          const std::vector<Observation>& obs, double sigma_prior,
                                          const Parameters& x0) {
  std::vector<SurveyModelScore> cand = SurveyModelCandidates(static_cast<int>(log.anchors.size()));
  const int k_folds = std::max(2, opt.cv_folds);
  const std::vector<int> fold = FoldOfEachRange(log, obs, k_folds);
  Parameters x_rich = x0;
  const double sigma = CommonRangeSigma(log, opt, obs, sigma_prior, cand.back(), x_rich);
  // loss[c][i]: held-out loss of range i under candidate c, scored at the
  // common sigma so that the candidates are compared on one scale.
  std::vector<std::vector<double>> loss(cand.size());
  for (std::size_t c = 0; c < cand.size(); ++c) {
    loss[c] = HeldOutLosses(log, opt, obs, fold, k_folds, sigma, StartOf(x_rich, cand[c]), cand[c]);
  }
  const std::size_t best = ScoreExcesses(loss, cand);
  cand[ChooseSimplest(cand, best)].chosen = true;
  return cand;
}

// RMS over the sphere of each fitted field (|c|, by the normalisation of
// Degree2Harmonics) and the share of its prior uncertainty the data removed.
template <typename SigmaOf>
void FillAnisotropyDiagnostics(const SurveyOptions& opt, const Parameters& x, const SigmaOf& sigma_of,
                               SurveyDiagnostics& diag) {
  const auto observed = [&](const auto& c) {
    if (opt.anisotropy_prior_sigma_m <= 0.0) return std::numeric_limits<double>::quiet_NaN();
    double sum = 0.0;
    const int n = static_cast<int>(c.size());
    for (int k = 0; k < n; ++k) {
      const double s = sigma_of(c.data(), k);
      // A block outside the problem (an anchor without ranges) has no
      // sigma: it stayed at its prior.
      sum += std::isfinite(s) ? 1.0 - std::min(1.0, s / opt.anisotropy_prior_sigma_m) : 0.0;
    }
    return sum / n;
  };
  for (const auto& c : opt.anisotropy_anchor_field ? x.c_A : std::vector<AnisotropyCoefficients>{}) {
    diag.anisotropy_rms_anchor.push_back(c.norm());
    diag.anisotropy_observed_anchor.push_back(observed(c));
  }
  diag.anisotropy_rms_tag = x.c_T.norm();
  diag.anisotropy_observed_tag = observed(x.c_T);
}

// The log must carry what a survey needs: a reference trajectory and ranges.
void CheckSurveyInputs(const io::FlightLog& log) {
  const std::string dir = log.folder.empty() ? "" : log.folder + "/";
  if (!log.truth || log.truth->empty()) {
    throw io::InputError(dir + "truth.csv", 0, "", "survey calibration needs truth.csv (reference trajectory)");
  }
  if (log.uwb.empty()) throw io::InputError(dir + "uwb.csv", 0, "", "survey calibration needs uwb.csv");
}

// Every range with the reference pose at its time stamp; a range without
// truth within max_truth_gap is dropped and counted. Too few left is bad input.
std::vector<Observation> PairRangesWithTruth(const io::FlightLog& log, double max_truth_gap, SurveyDiagnostics& diag) {
  const TruthInterpolator truth(*log.truth, max_truth_gap);
  std::vector<Observation> obs;
  obs.reserve(log.uwb.size());
  for (std::size_t k = 0; k < log.uwb.size(); ++k) {
    const io::UwbRange& u = log.uwb[k];
    const auto pose = truth.At(u.t_s);
    if (!pose) {
      ++diag.n_ranges_dropped_truth_gap;
      continue;
    }
    obs.push_back(
        {log.AnchorIndex(u.anchor), static_cast<int>(k), pose->p_WB, Eigen::Quaterniond(pose->R_WB), u.range_m});
  }
  diag.n_ranges_used = static_cast<int>(obs.size());
  if (obs.size() < 10 * log.anchors.size()) {
    const std::string dir = log.folder.empty() ? "" : log.folder + "/";
    throw io::InputError(dir + "uwb.csv", 0, "t",
                         "only " + std::to_string(obs.size()) + " ranges fall inside truth.csv (with no gap > " +
                             std::to_string(max_truth_gap) + " s); check the time bases");
  }
  return obs;
}

// The unknowns at their priors: anchors from anchors.yaml, everything else 0;
// the anisotropy projections fixed from these priors.
Parameters PriorParameters(const io::FlightLog& log, const std::vector<Observation>& obs) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  Parameters x;
  x.p_WA.resize(n_anchors);
  for (int a = 0; a < n_anchors; ++a) x.p_WA[a] = log.anchors[a].p_WA;
  x.bias.assign(n_anchors, 0.0);
  x.c_A.assign(n_anchors, AnisotropyCoefficients::Zero());
  x.P_A = AnisotropyProjections(log, obs);
  x.m_T = TagHarmonicMeans(log, obs);
  return x;
}

// The chosen candidate's range model replaces the options' own.
void ApplyChosenModel(const std::vector<SurveyModelScore>& scores, SurveyOptions& opt) {
  for (const auto& c : scores) {
    if (!c.chosen) continue;
    opt.bias = c.bias;
    opt.estimate_tag_offset = c.tag_offset;
    opt.estimate_anisotropy = c.anisotropy;
  }
}

// The final fit: its problem (for the covariance) and how the solve went.
struct FinalFit {
  std::unique_ptr<SurveyProblem> problem;
  SolveOutcome outcome;
  double sigma{};  // [m] range sigma of the last solve
};

// Fits opt's model from x (the priors). With auto_sigma, a first solve at
// sigma_prior, then a second at the robust spread of its residuals.
FinalFit FitModel(const io::FlightLog& log, const SurveyOptions& opt, const std::vector<Observation>& obs,
                  double sigma_prior, bool auto_sigma, Parameters& x) {
  FinalFit fit;
  fit.sigma = sigma_prior;
  for (int pass = 0; pass < (auto_sigma ? 2 : 1); ++pass) {
    if (pass == 1) {
      const ResidualStats s = Summarise(Residuals(x, opt.bias, log.meta.tag_offset_B_m, obs));
      fit.sigma = std::max(s.robust_sigma, 1e-3);
    }
    fit.problem = std::make_unique<SurveyProblem>(log, opt, obs, fit.sigma);
    fit.outcome = fit.problem->Solve(x, opt.max_iterations);
  }
  return fit;
}

// Covariance of every free block, jointly (for correlations), from the
// Jacobian at the solution with the robust loss's IRLS weights (as the solver
// saw the ranges). Each anchor's ranges count with weight 1 / tau_a, tau_a the
// integrated autocorrelation time of its residual series (kept in diag):
// residuals that stay correlated over many ranges (unmodelled antenna and
// multipath errors that vary slowly along the path) carry n / tau_a
// independent samples' worth of information, not n.
JacobianCovariance CorrelatedCovariance(const io::FlightLog& log, const SurveyOptions& opt,
                                        const std::vector<Observation>& obs, const std::vector<double>& e_solved,
                                        const FinalFit& fit, const Parameters& x, SurveyDiagnostics& diag) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  std::vector<std::vector<double>> series(n_anchors);
  for (std::size_t i = 0; i < obs.size(); ++i) series[obs[i].anchor].push_back(e_solved[i]);
  diag.autocorrelation_time.assign(n_anchors, 1.0);
  for (int a = 0; a < n_anchors; ++a) {
    if (opt.correlated_residuals) diag.autocorrelation_time[a] = IntegratedAutocorrelationTime(series[a]);
  }
  const SurveyProblem& problem = *fit.problem;
  const int dim = problem.Dim();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);  // not used: the gradient at the optimum
  NormalAccumulator acc(n_anchors);
  for (const auto& o : obs) {
    const RangeRow row = problem.Row(x, o);
    acc.Add(o.anchor, row, problem.RobustWeight(row.r) / diag.autocorrelation_time[o.anchor]);
  }
  acc.AddTo(H, g);
  problem.AddPriors(x, nullptr, &H, nullptr);
  const Eigen::MatrixXd H_full = H.selfadjointView<Eigen::Lower>();
  std::map<const double*, int> offset;
  for (const auto& [b, col] : problem.FreeBlocks(x)) offset[b] = col;
  return CovarianceFromInformation(H_full, std::move(offset));
}

// Per-anchor residual statistics, histograms and outliers (diag.anchors);
// returns each anchor's summed line of sight from the tag (not normalised).
std::vector<Eigen::Vector3d> FillResidualDiagnostics(const io::FlightLog& log, const SurveyOptions& opt,
                                                     const std::vector<Observation>& obs,
                                                     const std::vector<double>& e_before,
                                                     const std::vector<double>& e_after, const Parameters& x,
                                                     SurveyDiagnostics& diag) {
  const int n_anchors = static_cast<int>(log.anchors.size());
  const double outlier_threshold = opt.outlier_sigmas * diag.after.robust_sigma;
  std::vector<std::vector<double>> eb(n_anchors), ea(n_anchors);
  std::vector<Eigen::Vector3d> los(n_anchors, Eigen::Vector3d::Zero());
  diag.anchors.resize(n_anchors);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int a = obs[i].anchor;
    eb[a].push_back(e_before[i]);
    ea[a].push_back(e_after[i]);
    if (std::abs(e_after[i] - diag.after.median) > outlier_threshold) {
      ++diag.anchors[a].n_outliers;
      diag.anchors[a].outlier_lines.push_back(log.uwb[obs[i].uwb_row].line);
    }
    const Eigen::Vector3d p_WT = obs[i].p_WB + obs[i].q_WB * (log.meta.tag_offset_B_m + x.dtag_B);
    los[a] += (x.p_WA[a] - p_WT).normalized();
  }
  for (int a = 0; a < n_anchors; ++a) {
    AnchorDiagnostics& d = diag.anchors[a];
    d.id = log.anchors[a].id;
    d.before = Summarise(eb[a]);
    d.after = Summarise(ea[a]);
    d.hist_before = Histogram(eb[a]);
    d.hist_after = Histogram(ea[a]);
  }
  return los;
}

// Anchor a's estimate with its sigmas (the prior's when it had no ranges).
// With the tag field, anchor a's range bias in the file is b - c_T . m_T[a]
// (the field's mean over the anchor's ranges, removed from the field inside
// the fit; TagHarmonicMean), so that "bias + c_T . Y2(u_T)" is the fitted
// model exactly. Its sigma is that of the linear combination, from the joint
// covariance of the bias and c_T.
void AddCentredFieldBias(const SurveyOptions& opt, Parameters& x, const JacobianCovariance& jc, int a,
                         AnchorEstimate& est) {
  const TagHarmonicMean& m = x.m_T[a];
  est.range_bias_m = est.range_bias_m.value_or(0.0) - x.c_T.dot(m);
  const auto ic = jc.offset.find(x.c_T.data());
  if (ic == jc.offset.end()) return;
  const int n = static_cast<int>(jc.C.rows());
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
  grad.segment<kTagAnisotropyTerms>(ic->second) = -m;
  if (opt.bias != BiasModel::kNone) {
    const auto ib = jc.offset.find(BiasBlock(x, opt.bias, a));
    if (ib != jc.offset.end()) grad[ib->second] = 1.0;
  }
  est.range_bias_sigma_m = std::sqrt(std::max(grad.dot(jc.C * grad), 0.0));
}

AnchorEstimate EstimateOfAnchor(const io::FlightLog& log, const SurveyOptions& opt, Parameters& x,
                                const JacobianCovariance& jc, int a, bool no_ranges,
                                std::vector<std::string>& warnings) {
  AnchorEstimate est;
  est.id = log.anchors[a].id;
  est.p_WA = x.p_WA[a];
  for (int k = 0; k < 3; ++k) est.position_sigma_m[k] = jc.Sigma(x.p_WA[a].data(), k);
  if (no_ranges) {
    // Not in the problem: the estimate is the prior, and so is its sigma.
    est.position_sigma_m.setConstant(log.anchors[a].sigma_m);
    warnings.push_back("anchor " + std::to_string(est.id) + ": no usable ranges, left at its prior");
  }
  if (opt.bias != BiasModel::kNone) {
    const double* b = BiasBlock(x, opt.bias, a);
    est.range_bias_m = *b;
    est.range_bias_sigma_m = jc.Sigma(b, 0);
  }
  if (opt.estimate_anisotropy) AddCentredFieldBias(opt, x, jc, a, est);
  return est;
}

// Correlation of anchor a's bias with its position along its mean line of
// sight `los` (from the joint covariance); 0 when either is not free.
double BiasLosCorrelation(const SurveyOptions& opt, Parameters& x, const JacobianCovariance& jc, int a,
                          const Eigen::Vector3d& los) {
  const double* b = BiasBlock(x, opt.bias, a);
  const auto ip = jc.offset.find(x.p_WA[a].data());
  const auto ib = jc.offset.find(b);
  if (ip == jc.offset.end() || ib == jc.offset.end() || los.norm() <= 0.0 || !jc.ok) return 0.0;
  const Eigen::Vector3d u = los.normalized();
  const Eigen::Matrix3d Cpp = jc.C.block<3, 3>(ip->second, ip->second);
  const Eigen::Vector3d Cpb = jc.C.block<3, 1>(ip->second, ib->second);
  const double var_b = jc.C(ib->second, ib->second);
  return u.dot(Cpb) / std::sqrt(u.dot(Cpp * u) * var_b);
}

// Observability warnings of one anchor, from the covariance rather than from
// geometry rules.
void AddObservabilityWarnings(const io::AnchorPrior& prior, const SurveyOptions& opt, const AnchorEstimate& est,
                              const AnchorDiagnostics& d, bool cov_ok, std::vector<std::string>& warnings) {
  if (cov_ok && prior.sigma_m > 0.0) {
    const Eigen::Vector3d& s = est.position_sigma_m;
    const double horiz = 0.5 * (s.x() + s.y());
    if (s.z() > 0.05 && s.z() > 3.0 * horiz) {
      std::ostringstream w;
      w << std::setprecision(3) << "anchor " << d.id << ": height weakly determined (sigma_z " << s.z()
        << " m vs horizontal " << horiz << " m)";
      warnings.push_back(w.str());
    }
    const double prior_sigma = prior.sigma_m * opt.anchor_prior_sigma_scale;
    if (opt.anchor_prior_sigma_scale > 0.0 && s.maxCoeff() > 0.7 * prior_sigma) {
      std::ostringstream w;
      w << std::setprecision(3) << "anchor " << d.id << ": position sigma " << s.maxCoeff()
        << " m is close to the prior sigma " << prior_sigma
        << " m: the ranges add little, the estimate is mostly the prior";
      warnings.push_back(w.str());
    }
  }
  if (std::abs(d.bias_los_correlation) > 0.9) {
    std::ostringstream w;
    w << std::setprecision(3) << "anchor " << d.id << ": range bias and position along the line of sight are "
      << "strongly correlated (" << d.bias_los_correlation
      << "): the anchor is seen from one side; bias and distance trade against each other (stronger priors or "
         "more varied viewpoints needed)";
    warnings.push_back(w.str());
  }
}

// The shared part of the range model: residual spread, scale, tag offset.
template <typename SigmaOf>
void FillRangeModel(const io::FlightLog& log, const SurveyOptions& opt, const Parameters& x,
                    const SurveyDiagnostics& diag, const SigmaOf& sigma_of, RangeModelEstimate& rm) {
  rm.residual_sigma_m = diag.after.robust_sigma;
  if (opt.estimate_scale) {
    rm.scale = x.scale;
    rm.scale_sigma = sigma_of(&x.scale, 0);
  }
  if (opt.estimate_tag_offset) {
    rm.tag_offset_B_m = log.meta.tag_offset_B_m + x.dtag_B;
    for (int k = 0; k < 3; ++k) rm.tag_offset_sigma_m[k] = sigma_of(x.dtag_B.data(), k);
  }
  if (opt.estimate_anisotropy) {
    rm.tag_anisotropy_B_m = x.c_T;
    for (int k = 0; k < kTagAnisotropyTerms; ++k) rm.tag_anisotropy_sigma_m[k] = sigma_of(x.c_T.data(), k);
  }
}

}  // namespace

std::vector<SurveyModelScore> SurveyModelCandidates(int n_anchors) {
  // Order of preference. A shared bias comes before no bias: every two-way
  // range carries the antenna delays of the tag, so the common offset is the
  // physical baseline, and "no bias" (its special case b = 0) is taken only
  // when it does better. Then the tag offset, then one bias per anchor.
  // The anisotropy comes before the per-anchor biases: its coefficients are
  // held by a prior, while a free bias per anchor trades against the
  // anchor's distance whenever the anchor sees the tag from one side.
  const auto make = [&](BiasModel b, bool tag, bool aniso) {
    const int nb = b == BiasModel::kNone ? 0 : (b == BiasModel::kShared ? 1 : n_anchors);
    return SurveyModelScore{.bias = b,
                            .tag_offset = tag,
                            .anisotropy = aniso,
                            .n_parameters = nb + (tag ? 3 : 0) + (aniso ? kTagAnisotropyTerms : 0)};
  };
  return {make(BiasModel::kShared, false, false),  make(BiasModel::kNone, false, false),
          make(BiasModel::kShared, true, false),   make(BiasModel::kNone, true, false),
          make(BiasModel::kShared, true, true),    make(BiasModel::kPerAnchor, false, false),
          make(BiasModel::kPerAnchor, true, false)};
}

std::string SurveyModelName(BiasModel bias, bool tag_offset, bool anisotropy) {
  std::string s =
      bias == BiasModel::kNone ? "no bias" : (bias == BiasModel::kShared ? "shared bias" : "per-anchor bias");
  if (tag_offset) s += " + tag offset";
  return anisotropy ? s + " + anisotropy" : s;
}

std::string CheckAnchorGeometry(const io::FlightLog& log) {
  const std::string file = log.folder.empty() ? "anchors.yaml" : log.folder + "/anchors.yaml";
  const int n = static_cast<int>(log.anchors.size());
  if (n < 3) {
    throw io::InputError(file, 0, "anchors",
                         "only " + std::to_string(n) + " anchors: at least 3 non-collinear anchors are needed");
  }
  Eigen::MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i) P.row(i) = log.anchors[i].p_WA.transpose();
  const Eigen::RowVector3d c = P.colwise().mean();
  P.rowwise() -= c;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(P);
  // RMS extent of the anchors along each principal axis [m].
  const Eigen::Vector3d extent = svd.singularValues() / std::sqrt(static_cast<double>(n));
  if (extent[1] < 0.05) {
    std::ostringstream s;
    s << "anchors are collinear (spread across the line " << extent[1]
      << " m RMS < 0.05 m): the tag position about that line is unobservable; move at least one anchor off the line";
    throw io::InputError(file, 0, "anchors", s.str());
  }
  if (extent[2] < 0.2) {
    std::ostringstream s;
    s << std::setprecision(3) << "anchors are nearly coplanar (RMS spread off their plane " << extent[2]
      << " m): position across that plane (usually height) is weakly determined by these anchors, and anchor heights "
         "rest on the tag's own excursion across the plane";
    return s.str();
  }
  return "";
}

SurveyOutput RunSurveyCalibration(const io::FlightLog& log, const SurveyOptions& options) {
  SurveyOptions opt = options;
  CheckSurveyInputs(log);
  SurveyOutput out;
  SurveyDiagnostics& diag = out.diagnostics;
  CalibrationResult& res = out.result;
  res.method = "survey";
  const std::string coplanar = CheckAnchorGeometry(log);
  if (!coplanar.empty()) res.warnings.push_back(coplanar);

  const std::vector<Observation> obs = PairRangesWithTruth(log, opt.max_truth_gap_s, diag);
  Parameters x = PriorParameters(log, obs);
  const std::vector<double> e_before = Residuals(x, opt.bias, log.meta.tag_offset_B_m, obs);
  diag.before = Summarise(e_before);

  // Range sigma: user-given, or estimated. The first solve uses the robust
  // spread at the prior (a conservative upper bound: it contains the anchor
  // errors); the second uses the spread of the converged residuals.
  const auto t0 = std::chrono::steady_clock::now();
  const bool auto_sigma = opt.range_sigma_m <= 0.0;
  const double sigma_prior = auto_sigma ? std::max(diag.before.robust_sigma, 0.01) : opt.range_sigma_m;
  if (opt.select_model) {
    diag.model_scores = SelectModel(log, opt, obs, sigma_prior, x);
    ApplyChosenModel(diag.model_scores, opt);
  }
  FinalFit fit = FitModel(log, opt, obs, sigma_prior, auto_sigma, x);
  diag.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  diag.range_sigma_used = fit.sigma;
  diag.solver_summary = fit.outcome.summary;
  if (!fit.outcome.usable) throw std::runtime_error("survey calibration: solver failed: " + fit.outcome.summary);

  const std::vector<double> e_after = Residuals(x, opt.bias, log.meta.tag_offset_B_m, obs);
  const JacobianCovariance jc = CorrelatedCovariance(log, opt, obs, e_after, fit, x, diag);
  if (!jc.ok) {
    res.warnings.push_back(
        "covariance could not be computed (the problem is rank deficient): some parameters are not determined by "
        "these data; sigmas are reported as NaN");
  }
  const auto sigma_of = [&](const double* b, int k) { return jc.Sigma(b, k); };

  diag.after = Summarise(e_after);
  const std::vector<Eigen::Vector3d> los = FillResidualDiagnostics(log, opt, obs, e_before, e_after, x, diag);
  for (int a = 0; a < static_cast<int>(log.anchors.size()); ++a) {
    AnchorDiagnostics& d = diag.anchors[a];
    AnchorEstimate est = EstimateOfAnchor(log, opt, x, jc, a, d.before.n == 0, res.warnings);
    if (opt.bias != BiasModel::kNone) d.bias_los_correlation = BiasLosCorrelation(opt, x, jc, a, los[a]);
    AddObservabilityWarnings(log.anchors[a], opt, est, d, jc.ok, res.warnings);
    res.anchors.push_back(est);
  }
  if (opt.estimate_anisotropy) FillAnisotropyDiagnostics(opt, x, sigma_of, diag);
  FillRangeModel(log, opt, x, diag, sigma_of, res.range_model);
  if (opt.estimate_anisotropy && opt.anisotropy_anchor_field) {
    res.warnings.push_back(
        "the per-anchor anisotropy fields are not written in the calibration file (only the tag's field is): a "
        "consumer of the file corrects the ranges without them");
  }
  res.report_markdown = SurveyReport(log, opt, out);
  return out;
}

}  // namespace quadsmc::calibration
