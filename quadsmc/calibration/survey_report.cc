// Markdown report of a survey run (docs/calibration.md, "Survey calibration").
#include "quadsmc/calibration/survey_report.h"

#include <iomanip>
#include <sstream>

namespace quadsmc::calibration {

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

// The range model and the settings of the run.
void RangeModelSection(std::ostream& m, const SurveyOptions& opt, const SurveyDiagnostics& d) {
  m << "## Range model\n\n";
  m << "rho = (1 + s) |p_WA - p_WT| + b_A, p_WT = p_WB + R_WB (tag_offset_B + dtag_B)\n\n";
  m << "- bias: " << Name(opt.bias);
  if (opt.bias != BiasModel::kNone) {
    m << (opt.bias_prior_sigma_m > 0 ? ", zero-mean prior sigma " + Cm(opt.bias_prior_sigma_m) + " cm" : ", no prior");
  }
  m << "\n- range scale s: " << (opt.estimate_scale ? "estimated" : "fixed at 0");
  if (opt.estimate_scale && opt.scale_prior_sigma > 0) m << ", prior sigma " << opt.scale_prior_sigma;
  m << "\n- tag offset correction dtag_B: " << (opt.estimate_tag_offset ? "estimated" : "fixed at 0");
  if (opt.estimate_tag_offset && opt.tag_offset_prior_sigma_m > 0)
    m << ", prior sigma " << Cm(opt.tag_offset_prior_sigma_m) << " cm";
  m << "\n- antenna anisotropy: ";
  if (opt.estimate_anisotropy) {
    m << "estimated, + c_T . Y(u_T) (degree-2 spherical harmonics of the ray direction in the tag's frame)";
    if (opt.anisotropy_anchor_field) {
      m << " + c_A . Y2(u_A) (degree 2 in each anchor's frame, less its constant and linear parts over the "
           "directions that anchor saw)";
    }
    if (opt.anisotropy_prior_sigma_m > 0) m << ", prior sigma " << Cm(opt.anisotropy_prior_sigma_m) << " cm";
  } else {
    m << "not modelled";
  }
  m << "\n- anchor priors: anchors.yaml sigma x " << opt.anchor_prior_sigma_scale
    << (opt.anchor_prior_sigma_scale > 0 ? "" : " (priors off)") << "\n";
  m << "- robust loss: " << Name(opt.loss) << ", scale " << opt.loss_scale_sigmas << " sigma; range sigma used "
    << Cm(d.range_sigma_used) << " cm" << (opt.range_sigma_m > 0 ? " (given)" : " (estimated, 1.4826 MAD)") << "\n";
  m << "- ranges used: " << d.n_ranges_used << "; dropped (no truth within " << opt.max_truth_gap_s * 1e3
    << " ms, truth gaps): " << d.n_ranges_dropped_truth_gap << "\n\n";
}

// Every candidate's score and the choice.
void ModelSelectionSection(std::ostream& m, const SurveyOptions& opt, const SurveyDiagnostics& d) {
  m << "## Model selection\n\n";
  if (d.model_scores.empty()) {
    m << "Model given by the user (no selection).\n\n";
  } else {
    m << "Each candidate fitted to all ranges, then scored by " << opt.cv_folds
      << "-fold cross-validation over time blocks (leave-fold-out refit by one Gauss-Newton step): mean Huber "
         "loss of the held-out range residuals (scale "
      << opt.loss_scale_sigmas
      << " x the range sigma of the richest candidate). Chosen: the first candidate in this order that the best does "
         "not beat significantly (excess within 2.326 standard errors, one-sided 99 %; the standard error from the "
         "paired per-range differences with their autocorrelation time).\n\n";
    m << "| model | parameters | sigma [cm] | CV loss | excess over best | its SE | |\n|---|---|---|---|---|---|---|\n";
    for (const auto& c : d.model_scores) {
      m << "| " << SurveyModelName(c.bias, c.tag_offset, c.anisotropy) << " | " << c.n_parameters << " | "
        << Cm(c.range_sigma_m) << " | " << std::setprecision(5) << c.cv_loss << " | " << c.cv_loss_excess << " | "
        << c.cv_loss_excess_se << " | " << (c.chosen ? "**chosen**" : "") << " |\n";
    }
    m << "\n";
  }
}

// The warnings of the result.
void WarningsSection(std::ostream& m, const CalibrationResult& r) {
  m << "## Warnings\n\n";
  if (r.warnings.empty()) m << "none\n";
  for (const auto& w : r.warnings) m << "- " << w << "\n";
}

// Prior against estimate per anchor, then the shared range-model terms.
void AnchorsSection(std::ostream& m, const io::FlightLog& log, const SurveyOptions& opt, const SurveyDiagnostics& d,
                    const CalibrationResult& r) {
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
    m << "| " << e.id << " | " << p.p_WA.x() << ", " << p.p_WA.y() << ", " << p.p_WA.z() << " | " << p.sigma_m << " | "
      << e.p_WA.x() << ", " << e.p_WA.y() << ", " << e.p_WA.z() << " | " << Cm(e.position_sigma_m.x()) << ", "
      << Cm(e.position_sigma_m.y()) << ", " << Cm(e.position_sigma_m.z()) << " | " << Cm((e.p_WA - p.p_WA).norm())
      << " | ";
    if (e.range_bias_m) {
      m << Cm(*e.range_bias_m) << " +- " << Cm(e.range_bias_sigma_m);
    } else {
      m << "-";
    }
    m << " | " << std::setprecision(2) << d.anchors[a].bias_los_correlation << " |\n";
  }
  m.unsetf(std::ios::floatfield);
  m << std::setprecision(6);
  if (r.range_model.scale)
    m << "\nRange scale s = " << *r.range_model.scale << " +- " << r.range_model.scale_sigma << "\n";
  if (r.range_model.tag_offset_B_m) {
    const auto& t = *r.range_model.tag_offset_B_m;
    const auto& s = r.range_model.tag_offset_sigma_m;
    m << "\nTag offset tag_offset_B (log.yaml + correction) = [" << Cm(t.x()) << ", " << Cm(t.y()) << ", " << Cm(t.z())
      << "] cm +- [" << Cm(s.x()) << ", " << Cm(s.y()) << ", " << Cm(s.z()) << "] cm\n";
  }
}

// The fitted direction-dependent fields, when estimated.
void AnisotropySection(std::ostream& m, const SurveyOptions& opt, const SurveyDiagnostics& d,
                       const CalibrationResult& r) {
  if (opt.estimate_anisotropy) {
    m << "\n## Antenna anisotropy\n\nRMS over all directions of the fitted direction-dependent bias, and the share "
         "of its prior uncertainty the data removed (0: never seen, the field stays at its prior of zero; 1: fully "
         "determined). The field is only meaningful for the directions the tag was seen from.\n\n";
    m << "| antenna | RMS [cm] | determined by the data |\n|---|---|---|\n";
    for (std::size_t a = 0; a < d.anisotropy_rms_anchor.size(); ++a) {
      m << "| anchor " << r.anchors[a].id << " | " << Cm(d.anisotropy_rms_anchor[a]) << " | " << std::setprecision(2)
        << d.anisotropy_observed_anchor[a] << " |\n";
    }
    m << "| tag | " << Cm(d.anisotropy_rms_tag) << " | " << std::setprecision(2) << d.anisotropy_observed_tag << " |\n";
    m << std::setprecision(6);
  }
}

// Residual statistics before and after, per anchor and for all.
void ResidualsSection(std::ostream& m, const SurveyOptions& opt, const SurveyDiagnostics& d) {
  m << "\n## Range residuals e = measured - model [cm], before (prior anchors, no bias/scale) and after\n\n";
  m << "| anchor | n | before median | before 1.48MAD | before RMS | after median | after 1.48MAD | after RMS | "
       "outliers |\n";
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
}

// Residual histograms and the outliers' uwb.csv lines.
void HistogramsAndOutliersSection(std::ostream& m, const SurveyDiagnostics& d) {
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
}

// How the solve went.
void SolverSection(std::ostream& m, const SurveyDiagnostics& d) {
  m << "\n## Solver\n\n" << d.solver_summary << "\n\nSolve time " << d.solve_seconds << " s.\n";
  m << "\nNot estimated in this run: IMU (survey uses the reference trajectory only); the imu section is left out.\n";
}
}  // namespace

std::string SurveyReport(const io::FlightLog& log, const SurveyOptions& opt, const SurveyOutput& out) {
  const auto& d = out.diagnostics;
  const auto& r = out.result;
  std::ostringstream m;
  m << "# quadsmc calibration report: survey\n\n";
  m << "Log: `" << log.folder << "`\n\n";
  RangeModelSection(m, opt, d);
  ModelSelectionSection(m, opt, d);
  WarningsSection(m, r);
  AnchorsSection(m, log, opt, d, r);
  AnisotropySection(m, opt, d, r);
  ResidualsSection(m, opt, d);
  HistogramsAndOutliersSection(m, d);
  SolverSection(m, d);
  return m.str();
}

}  // namespace quadsmc::calibration
