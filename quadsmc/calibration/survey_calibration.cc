#include "quadsmc/calibration/survey_calibration.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <ceres/ceres.h>

#include <Eigen/SVD>

#include "quadsmc/calibration/jacobian_covariance.h"
#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/calibration/truth_interpolation.h"

namespace quadsmc::calibration {
namespace {

// A range with the reference pose of B at its time stamp.
struct Observation {
  int anchor{};  // index into log.anchors
  Eigen::Vector3d p_WB{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d R_WB{Eigen::Matrix3d::Identity()};
  double range{};
  int line{};
};

// The unknowns, in stable storage (Ceres keeps raw pointers).
struct Parameters {
  std::vector<Eigen::Vector3d> p_WA;
  std::vector<double> bias;  // one per anchor; with kShared all residuals use bias[0]
  double scale{0.0};
  Eigen::Vector3d dtag_B{Eigen::Vector3d::Zero()};
};

double* BiasBlock(Parameters& x, BiasModel m, int anchor) {
  return m == BiasModel::kShared ? &x.bias[0] : &x.bias[anchor];
}

double Predict(const Parameters& x, BiasModel m, const Eigen::Vector3d& tag_offset_B, const Observation& o) {
  const Eigen::Vector3d p_WT = o.p_WB + o.R_WB * (tag_offset_B + x.dtag_B);
  const double b = m == BiasModel::kShared ? x.bias[0] : x.bias[o.anchor];
  return (1.0 + x.scale) * (x.p_WA[o.anchor] - p_WT).norm() + b;
}

std::vector<double> Residuals(const Parameters& x, BiasModel m, const Eigen::Vector3d& tag_offset_B,
                              const std::vector<Observation>& obs) {
  std::vector<double> e(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) e[i] = obs[i].range - Predict(x, m, tag_offset_B, obs[i]);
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

struct SolveOutcome {
  std::string summary;
  bool usable{};
};

SolveOutcome Solve(const io::FlightLog& log, const SurveyOptions& opt, const std::vector<Observation>& obs,
                   double sigma, Parameters& x, ceres::Problem* problem_out_owner,
                   std::vector<std::pair<const double*, int>>* free_blocks,
                   std::vector<ceres::ResidualBlockId>* range_ids) {
  ceres::Problem& problem = *problem_out_owner;
  const int n_anchors = static_cast<int>(log.anchors.size());
  ceres::LossFunction* loss = nullptr;
  const double k = opt.loss_scale_sigmas;
  if (opt.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(k);
  if (opt.loss == RobustLoss::kCauchy) loss = new ceres::CauchyLoss(k);
  range_ids->clear();
  for (const auto& o : obs) {
    range_ids->push_back(problem.AddResidualBlock(
        RangeResidual::Create(o.p_WB, o.R_WB, log.meta.tag_offset_B, o.range, sigma), loss, x.p_WA[o.anchor].data(),
        BiasBlock(x, opt.bias, o.anchor), &x.scale, x.dtag_B.data()));
  }
  for (int a = 0; a < n_anchors; ++a) {
    const double* p = x.p_WA[a].data();
    if (!problem.HasParameterBlock(p)) continue;  // an anchor without ranges is left out of the problem
    const double s = log.anchors[a].sigma;
    if (s <= 0.0) {
      problem.SetParameterBlockConstant(x.p_WA[a].data());
    } else if (opt.anchor_prior_sigma_scale > 0.0) {
      problem.AddResidualBlock(VectorPriorResidual<3>::Create(log.anchors[a].p_WA, s * opt.anchor_prior_sigma_scale),
                               nullptr, x.p_WA[a].data());
    }
  }
  const int n_bias = opt.bias == BiasModel::kShared ? 1 : n_anchors;
  for (int a = 0; a < n_bias; ++a) {
    double* b = &x.bias[a];
    if (!problem.HasParameterBlock(b)) continue;
    if (opt.bias == BiasModel::kNone) {
      problem.SetParameterBlockConstant(b);
    } else if (opt.bias_prior_sigma > 0.0) {
      problem.AddResidualBlock(VectorPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>::Zero(), opt.bias_prior_sigma),
                               nullptr, b);
    }
  }
  if (!opt.estimate_scale) {
    problem.SetParameterBlockConstant(&x.scale);
  } else if (opt.scale_prior_sigma > 0.0) {
    problem.AddResidualBlock(VectorPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>::Zero(), opt.scale_prior_sigma),
                             nullptr, &x.scale);
  }
  if (!opt.estimate_tag_offset) {
    problem.SetParameterBlockConstant(x.dtag_B.data());
  } else if (opt.tag_offset_prior_sigma > 0.0) {
    problem.AddResidualBlock(VectorPriorResidual<3>::Create(Eigen::Vector3d::Zero(), opt.tag_offset_prior_sigma),
                             nullptr, x.dtag_B.data());
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = opt.max_iterations;
  so.num_threads = opt.num_threads;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  if (free_blocks) {
    free_blocks->clear();
    std::vector<double*> blocks;
    problem.GetParameterBlocks(&blocks);
    for (double* b : blocks) {
      if (!problem.IsParameterBlockConstant(b)) free_blocks->push_back({b, problem.ParameterBlockSize(b)});
    }
  }
  return {summary.BriefReport(), summary.IsSolutionUsable()};
}

}  // namespace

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

SurveyOutput RunSurveyCalibration(const io::FlightLog& log, const SurveyOptions& opt) {
  const std::string dir = log.folder.empty() ? "" : log.folder + "/";
  if (!log.truth || log.truth->empty()) {
    throw io::InputError(dir + "truth.csv", 0, "", "survey calibration needs truth.csv (reference trajectory)");
  }
  if (log.uwb.empty()) throw io::InputError(dir + "uwb.csv", 0, "", "survey calibration needs uwb.csv");
  SurveyOutput out;
  SurveyDiagnostics& diag = out.diagnostics;
  CalibrationResult& res = out.result;
  res.method = "survey";
  const std::string coplanar = CheckAnchorGeometry(log);
  if (!coplanar.empty()) res.warnings.push_back(coplanar);

  const int n_anchors = static_cast<int>(log.anchors.size());
  const TruthInterpolator truth(*log.truth, opt.max_truth_gap);
  std::vector<Observation> obs;
  obs.reserve(log.uwb.size());
  for (const auto& u : log.uwb) {
    const auto pose = truth.At(u.t);
    if (!pose) {
      ++diag.n_ranges_dropped_truth_gap;
      continue;
    }
    obs.push_back({log.AnchorIndex(u.anchor), pose->p_WB, pose->R_WB, u.range, u.line});
  }
  diag.n_ranges_used = static_cast<int>(obs.size());
  if (obs.size() < 10 * static_cast<std::size_t>(n_anchors)) {
    throw io::InputError(dir + "uwb.csv", 0, "t",
                         "only " + std::to_string(obs.size()) + " ranges fall inside truth.csv (with no gap > " +
                             std::to_string(opt.max_truth_gap) + " s); check the time bases");
  }

  Parameters x;
  x.p_WA.resize(n_anchors);
  for (int a = 0; a < n_anchors; ++a) x.p_WA[a] = log.anchors[a].p_WA;
  x.bias.assign(n_anchors, 0.0);

  const std::vector<double> e_before = Residuals(x, opt.bias, log.meta.tag_offset_B, obs);
  diag.before = Summarise(e_before);

  // Range sigma: user-given, or estimated. The first solve uses the robust
  // spread at the prior (a conservative upper bound: it contains the anchor
  // errors); the second uses the spread of the converged residuals.
  const auto t0 = std::chrono::steady_clock::now();
  const bool auto_sigma = opt.range_sigma <= 0.0;
  double sigma = auto_sigma ? std::max(diag.before.robust_sigma, 0.01) : opt.range_sigma;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<std::pair<const double*, int>> free_blocks;
  std::vector<ceres::ResidualBlockId> range_ids;
  SolveOutcome so;
  for (int pass = 0; pass < (auto_sigma ? 2 : 1); ++pass) {
    if (pass == 1) {
      const ResidualStats s = Summarise(Residuals(x, opt.bias, log.meta.tag_offset_B, obs));
      sigma = std::max(s.robust_sigma, 1e-3);
    }
    problem = std::make_unique<ceres::Problem>();
    so = Solve(log, opt, obs, sigma, x, problem.get(), &free_blocks, &range_ids);
  }
  diag.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  diag.range_sigma_used = sigma;
  diag.solver_summary = so.summary;
  if (!so.usable) throw std::runtime_error("survey calibration: solver failed: " + so.summary);

  // Covariance of every free block, jointly (for correlations), from the
  // Jacobian. Each anchor's ranges count with weight 1 / tau_a, tau_a the
  // integrated autocorrelation time of its residual series: residuals that
  // stay correlated over many ranges (unmodelled antenna and multipath
  // errors that vary slowly along the path) carry n / tau_a independent
  // samples' worth of information, not n.
  const std::vector<double> e_solved = Residuals(x, opt.bias, log.meta.tag_offset_B, obs);
  std::vector<ResidualGroup> groups(n_anchors + 1);
  {
    std::vector<std::vector<double>> series(n_anchors);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      series[obs[i].anchor].push_back(e_solved[i]);
      groups[obs[i].anchor].ids.push_back(range_ids[i]);
    }
    diag.autocorrelation_time.assign(n_anchors, 1.0);
    for (int a = 0; a < n_anchors; ++a) {
      if (opt.correlated_residuals) diag.autocorrelation_time[a] = IntegratedAutocorrelationTime(series[a]);
      groups[a].weight = 1.0 / diag.autocorrelation_time[a];
    }
    std::vector<ceres::ResidualBlockId> all;
    problem->GetResidualBlocks(&all);
    const std::set<ceres::ResidualBlockId> ranges(range_ids.begin(), range_ids.end());
    for (auto id : all) {
      if (!ranges.count(id)) groups[n_anchors].ids.push_back(id);  // the priors
    }
  }
  std::vector<double*> blocks;
  for (const auto& [b, n] : free_blocks) blocks.push_back(const_cast<double*>(b));
  const JacobianCovariance jc = ComputeJacobianCovariance(*problem, blocks, groups);
  const bool cov_ok = jc.ok;
  const Eigen::MatrixXd& C = jc.C;
  const std::map<const double*, int>& offset = jc.offset;
  if (!cov_ok) {
    res.warnings.push_back(
        "covariance could not be computed (the problem is rank deficient): some parameters are not determined by "
        "these data; sigmas are reported as NaN");
  }
  const auto sigma_of = [&](const double* b, int k) { return jc.Sigma(b, k); };

  // Estimates.
  const std::vector<double> e_after = Residuals(x, opt.bias, log.meta.tag_offset_B, obs);
  diag.after = Summarise(e_after);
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
      diag.anchors[a].outlier_lines.push_back(obs[i].line);
    }
    const Eigen::Vector3d p_WT = obs[i].p_WB + obs[i].R_WB * (log.meta.tag_offset_B + x.dtag_B);
    los[a] += (x.p_WA[a] - p_WT).normalized();
  }
  for (int a = 0; a < n_anchors; ++a) {
    AnchorDiagnostics& d = diag.anchors[a];
    d.id = log.anchors[a].id;
    d.before = Summarise(eb[a]);
    d.after = Summarise(ea[a]);
    d.hist_before = Histogram(eb[a]);
    d.hist_after = Histogram(ea[a]);

    AnchorEstimate est;
    est.id = log.anchors[a].id;
    est.p_WA = x.p_WA[a];
    for (int k = 0; k < 3; ++k) est.position_sigma[k] = sigma_of(x.p_WA[a].data(), k);
    if (eb[a].empty()) {
      // Not in the problem: the estimate is the prior, and so is its sigma.
      est.position_sigma.setConstant(log.anchors[a].sigma);
      res.warnings.push_back("anchor " + std::to_string(d.id) + ": no usable ranges, left at its prior");
    }
    if (opt.bias != BiasModel::kNone) {
      const double* b = opt.bias == BiasModel::kShared ? &x.bias[0] : &x.bias[a];
      est.range_bias = *b;
      est.range_bias_sigma = sigma_of(b, 0);
      const auto ip = offset.find(x.p_WA[a].data());
      const auto ib = offset.find(b);
      if (ip != offset.end() && ib != offset.end() && los[a].norm() > 0.0 && cov_ok) {
        const Eigen::Vector3d u = los[a].normalized();
        const Eigen::Matrix3d Cpp = C.block<3, 3>(ip->second, ip->second);
        const Eigen::Vector3d Cpb = C.block<3, 1>(ip->second, ib->second);
        const double var_b = C(ib->second, ib->second);
        d.bias_los_correlation = u.dot(Cpb) / std::sqrt(u.dot(Cpp * u) * var_b);
      }
    }
    res.anchors.push_back(est);

    // Observability warnings, from the covariance rather than from geometry rules.
    if (cov_ok && log.anchors[a].sigma > 0.0) {
      const Eigen::Vector3d& s = est.position_sigma;
      const double horiz = 0.5 * (s.x() + s.y());
      if (s.z() > 0.05 && s.z() > 3.0 * horiz) {
        std::ostringstream w;
        w << std::setprecision(3) << "anchor " << d.id << ": height weakly determined (sigma_z " << s.z()
          << " m vs horizontal " << horiz << " m)";
        res.warnings.push_back(w.str());
      }
      const double prior = log.anchors[a].sigma * opt.anchor_prior_sigma_scale;
      if (opt.anchor_prior_sigma_scale > 0.0 && s.maxCoeff() > 0.7 * prior) {
        std::ostringstream w;
        w << std::setprecision(3) << "anchor " << d.id << ": position sigma " << s.maxCoeff()
          << " m is close to the prior sigma " << prior << " m: the ranges add little, the estimate is mostly the prior";
        res.warnings.push_back(w.str());
      }
    }
    if (std::abs(d.bias_los_correlation) > 0.9) {
      std::ostringstream w;
      w << std::setprecision(3) << "anchor " << d.id << ": range bias and position along the line of sight are "
        << "strongly correlated (" << d.bias_los_correlation
        << "): the anchor is seen from one side; bias and distance trade against each other (stronger priors or "
           "more varied viewpoints needed)";
      res.warnings.push_back(w.str());
    }
  }
  res.range_model.residual_sigma_m = diag.after.robust_sigma;
  if (opt.estimate_scale) {
    res.range_model.scale = x.scale;
    res.range_model.scale_sigma = sigma_of(&x.scale, 0);
  }
  if (opt.estimate_tag_offset) {
    res.range_model.tag_offset_B = log.meta.tag_offset_B + x.dtag_B;
    for (int k = 0; k < 3; ++k) res.range_model.tag_offset_sigma[k] = sigma_of(x.dtag_B.data(), k);
  }
  res.report_markdown = SurveyReport(log, opt, out);
  return out;
}

namespace {
const char* Name(BiasModel m) {
  switch (m) {
    case BiasModel::kNone:
      return "none";
    case BiasModel::kShared:
      return "shared";
    case BiasModel::kPerAnchor:
      return "per-anchor";
  }
  return "?";
}
const char* Name(RobustLoss l) {
  switch (l) {
    case RobustLoss::kNone:
      return "none (least squares)";
    case RobustLoss::kHuber:
      return "Huber";
    case RobustLoss::kCauchy:
      return "Cauchy";
  }
  return "?";
}
std::string Cm(double m) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << 100.0 * m;
  return s.str();
}
}  // namespace

std::string SurveyReport(const io::FlightLog& log, const SurveyOptions& opt, const SurveyOutput& out) {
  const auto& d = out.diagnostics;
  const auto& r = out.result;
  std::ostringstream m;
  m << "# quadsmc calibration report: survey\n\n";
  m << "Log: `" << log.folder << "`\n\n";
  m << "## Range model\n\n";
  m << "rho = (1 + s) |p_WA - p_WT| + b_A, p_WT = p_WB + R_WB (tag_offset_B + dtag_B)\n\n";
  m << "- bias: " << Name(opt.bias);
  if (opt.bias != BiasModel::kNone) {
    m << (opt.bias_prior_sigma > 0 ? ", zero-mean prior sigma " + Cm(opt.bias_prior_sigma) + " cm" : ", no prior");
  }
  m << "\n- range scale s: " << (opt.estimate_scale ? "estimated" : "fixed at 0");
  if (opt.estimate_scale && opt.scale_prior_sigma > 0) m << ", prior sigma " << opt.scale_prior_sigma;
  m << "\n- tag offset correction dtag_B: " << (opt.estimate_tag_offset ? "estimated" : "fixed at 0");
  if (opt.estimate_tag_offset && opt.tag_offset_prior_sigma > 0) m << ", prior sigma " << Cm(opt.tag_offset_prior_sigma) << " cm";
  m << "\n- anchor priors: anchors.yaml sigma x " << opt.anchor_prior_sigma_scale
    << (opt.anchor_prior_sigma_scale > 0 ? "" : " (priors off)") << "\n";
  m << "- robust loss: " << Name(opt.loss) << ", scale " << opt.loss_scale_sigmas << " sigma; range sigma used "
    << Cm(d.range_sigma_used) << " cm" << (opt.range_sigma > 0 ? " (given)" : " (estimated, 1.4826 MAD)") << "\n";
  m << "- ranges used: " << d.n_ranges_used << "; dropped (no truth within " << opt.max_truth_gap * 1e3
    << " ms, truth gaps): " << d.n_ranges_dropped_truth_gap << "\n\n";

  m << "## Warnings\n\n";
  if (r.warnings.empty()) m << "none\n";
  for (const auto& w : r.warnings) m << "- " << w << "\n";
  m << "\n## Anchors: prior vs estimate\n\n1-sigma from the Jacobian at the solution, each anchor's ranges weighted by "
       "1 / tau (tau = integrated autocorrelation time of its residuals, in ranges):";
  for (std::size_t a = 0; a < d.autocorrelation_time.size(); ++a) {
    m << (a ? ", " : " ") << r.anchors[a].id << ": " << std::setprecision(3) << d.autocorrelation_time[a];
  }
  m << (opt.correlated_residuals ? "" : " (correlation ignored: white residuals assumed)") << "\n\n";
  m << "| id | prior [m] | prior sigma [m] | estimate [m] | sigma [cm] | moved [cm] | bias [cm] | bias-LOS corr |\n";
  m << "|---|---|---|---|---|---|---|---|\n";
  for (std::size_t a = 0; a < r.anchors.size(); ++a) {
    const auto& e = r.anchors[a];
    const auto& p = log.anchors[a];
    m << std::fixed << std::setprecision(3);
    m << "| " << e.id << " | " << p.p_WA.x() << ", " << p.p_WA.y() << ", " << p.p_WA.z() << " | " << p.sigma << " | "
      << e.p_WA.x() << ", " << e.p_WA.y() << ", " << e.p_WA.z() << " | " << Cm(e.position_sigma.x()) << ", "
      << Cm(e.position_sigma.y()) << ", " << Cm(e.position_sigma.z()) << " | " << Cm((e.p_WA - p.p_WA).norm())
      << " | ";
    if (e.range_bias) {
      m << Cm(*e.range_bias) << " +- " << Cm(e.range_bias_sigma);
    } else {
      m << "-";
    }
    m << " | " << std::setprecision(2) << d.anchors[a].bias_los_correlation << " |\n";
  }
  m.unsetf(std::ios::floatfield);
  m << std::setprecision(6);
  if (r.range_model.scale) m << "\nRange scale s = " << *r.range_model.scale << " +- " << r.range_model.scale_sigma << "\n";
  if (r.range_model.tag_offset_B) {
    const auto& t = *r.range_model.tag_offset_B;
    const auto& s = r.range_model.tag_offset_sigma;
    m << "\nTag offset tag_offset_B (log.yaml + correction) = [" << Cm(t.x()) << ", " << Cm(t.y()) << ", " << Cm(t.z())
      << "] cm +- [" << Cm(s.x()) << ", " << Cm(s.y()) << ", " << Cm(s.z()) << "] cm\n";
  }
  m << "\n## Range residuals e = measured - model [cm], before (prior anchors, no bias/scale) and after\n\n";
  m << "| anchor | n | before median | before 1.48MAD | before RMS | after median | after 1.48MAD | after RMS | outliers |\n";
  m << "|---|---|---|---|---|---|---|---|---|\n";
  const auto row = [&](const std::string& name, const ResidualStats& b, const ResidualStats& a, int n_out) {
    m << "| " << name << " | " << a.n << " | " << Cm(b.median) << " | " << Cm(b.robust_sigma) << " | " << Cm(b.rms)
      << " | " << Cm(a.median) << " | " << Cm(a.robust_sigma) << " | " << Cm(a.rms) << " | " << n_out << " ("
      << Cm(a.n ? static_cast<double>(n_out) / a.n : 0.0) << " %) |\n";
  };
  int total_out = 0;
  for (const auto& a : d.anchors) {
    row(std::to_string(a.id), a.before, a.after, a.n_outliers);
    total_out += a.n_outliers;
  }
  row("all", d.before, d.after, total_out);
  m << "\nOutlier: |e - median| > " << opt.outlier_sigmas << " x 1.48MAD after calibration.\n";

  m << "\n### Histograms (counts per bin; bin edges [m]: ";
  for (double e : kHistEdges) m << e << " ";
  m << ")\n\n```\n";
  for (const auto& a : d.anchors) {
    m << "anchor " << std::setw(3) << a.id << " before:";
    for (int c : a.hist_before) m << std::setw(6) << c;
    m << "\n           after: ";
    for (int c : a.hist_after) m << std::setw(6) << c;
    m << "\n";
  }
  m << "```\n\n### Outlier ranges (uwb.csv line numbers)\n\n";
  for (const auto& a : d.anchors) {
    m << "- anchor " << a.id << " (" << a.n_outliers << "):";
    for (int l : a.outlier_lines) m << " " << l;
    m << "\n";
  }
  m << "\n## Solver\n\n" << d.solver_summary << "\n\nSolve time " << d.solve_seconds << " s.\n";
  m << "\nNot estimated in this run: IMU (survey uses the reference trajectory only); the imu section is left out.\n";
  return m.str();
}

}  // namespace quadsmc::calibration
