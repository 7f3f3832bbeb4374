// Survey calibration: anchor positions and the range model from a log with a
// reference trajectory (truth.csv). See docs/calibration.md, "Survey".
#pragma once

#include <string>
#include <vector>

#include "quadsmc/calibration/calibration_result.h"
#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

enum class BiasModel { kNone, kShared, kPerAnchor };

/// The user-selectable range model and solver settings. Defaults are the
/// model that meets the real-data targets (docs/calibration.md).
struct SurveyOptions {
  /// Default kShared: one bias common to all anchors (the tag's own antenna
  /// delay); kPerAnchor trades against anchor distance when each anchor sees
  /// the tag from one side (docs/calibration.md).
  BiasModel bias{BiasModel::kShared};
  /// Zero-mean prior on each bias [m]; <= 0: no prior (bias free).
  double bias_prior_sigma_m{0.0};
  bool estimate_scale{false};
  /// Zero-mean prior on the range scale s; <= 0: no prior.
  double scale_prior_sigma{0.05};
  /// Estimate the antenna anisotropy: a range bias that is a smooth function
  /// of the ray's direction in the tag's frame (spherical harmonics of
  /// degree 2; docs/calibration.md, "Antenna anisotropy").
  bool estimate_anisotropy{false};
  /// With estimate_anisotropy, also a field per anchor in the anchor's own
  /// frame (degree 2, its constant and linear parts over the directions the
  /// anchor saw removed). Off by default: an anchor that sees the tag from
  /// one side cannot tell that field from its own position to second order,
  /// and on real logs it moves the anchors by tens of cm.
  bool anisotropy_anchor_field{false};
  /// Zero-mean prior on each anisotropy coefficient [m] (> 0: the field is
  /// regularised, and a direction pattern the data never saw stays at 0).
  double anisotropy_prior_sigma_m{0.02};
  /// Estimate a correction dtag_B to the tag lever arm of log.yaml.
  bool estimate_tag_offset{true};
  /// Zero-mean prior on dtag_B [m]; <= 0: no prior.
  double tag_offset_prior_sigma_m{0.2};
  /// Prior strength: anchors.yaml sigmas are multiplied by this. Smaller
  /// holds the anchors closer to the tape measure; <= 0 drops the priors
  /// (anchors free; an anchor with sigma 0 stays fixed regardless).
  double anchor_prior_sigma_scale{1.0};
  RobustLoss loss{RobustLoss::kHuber};
  /// Robust-loss scale in units of the range sigma.
  double loss_scale_sigmas{1.5};
  /// Range noise sigma [m]; <= 0: estimated as 1.4826 MAD of the residuals
  /// (one solve at a conservative sigma, re-estimate, solve again).
  double range_sigma_m{0.0};
  /// |e| > outlier_sigmas * robust sigma after calibration marks an outlier.
  double outlier_sigmas{3.0};
  double max_truth_gap_s{0.05};  ///< [s]
  /// Account for time-correlated range residuals in the sigmas (each
  /// anchor's ranges weighted by 1 / their integrated autocorrelation time);
  /// false: white residuals assumed (sigmas then shrink as 1/sqrt(n)).
  bool correlated_residuals{true};
  int max_iterations{100};
  int num_threads{2};
  /// Choose the range model from the data: every candidate of
  /// SurveyModelCandidates() is fitted and scored by blocked cross-validation
  /// of the range residuals (docs/calibration.md, "Model selection"); the
  /// chosen one replaces `bias` and `estimate_tag_offset`. false: the model
  /// is `bias` and `estimate_tag_offset` as given (the command line turns
  /// selection off when the user names a model).
  bool select_model{true};
  /// Number of cross-validation folds; the log is cut into 2 x cv_folds
  /// time blocks and fold f holds out blocks f and f + cv_folds.
  int cv_folds{5};
};

/// One candidate range model and its cross-validation score.
struct SurveyModelScore {
  BiasModel bias{BiasModel::kShared};
  bool tag_offset{};
  bool anisotropy{};
  int n_parameters{};  ///< range-model parameters (biases + tag offset + anisotropy)
  /// Mean robust loss (Huber, scale loss_scale_sigmas x the best fit's range
  /// sigma) of the held-out range residuals [1]; lower is better.
  double cv_loss{};
  /// cv_loss minus the best candidate's, and its standard error from the
  /// spread of the per-fold differences [1].
  double cv_loss_excess{};
  double cv_loss_excess_se{};
  double range_sigma_m{};  ///< 1.4826 MAD of this model's full-data residuals [m]
  bool chosen{};
};

/// The candidates in order of preference (the simplest that the best does
/// not beat significantly is chosen): shared bias, no bias, the same two with
/// the tag offset correction, shared bias + tag offset + anisotropy, then
/// per-anchor bias without and with the tag offset.
std::vector<SurveyModelScore> SurveyModelCandidates(int n_anchors);

/// Short name of a candidate, e.g. "per-anchor bias + tag offset".
std::string SurveyModelName(BiasModel bias, bool tag_offset, bool anisotropy = false);

/// Per-anchor diagnostics.
struct AnchorDiagnostics {
  int id{};
  ResidualStats before;  ///< residuals at the prior (no bias, no scale, log.yaml lever arm)
  ResidualStats after;
  int n_outliers{};
  std::vector<int> outlier_lines;  ///< uwb.csv line numbers
  /// Correlation of the bias with the position along the mean line of sight
  /// (from the tag to the anchor); 0 when the bias is not estimated.
  double bias_los_correlation{};
  std::vector<int> hist_before, hist_after;  ///< counts in kHistEdges bins
};

struct SurveyDiagnostics {
  int n_ranges_used{};
  int n_ranges_dropped_truth_gap{};  ///< no truth within max_truth_gap (or outside truth)
  double range_sigma_used{};         ///< [m]
  /// Integrated autocorrelation time of each anchor's residuals [ranges]
  /// (1 when correlated_residuals is off).
  std::vector<double> autocorrelation_time;
  ResidualStats before, after;  ///< all anchors
  std::vector<AnchorDiagnostics> anchors;
  /// Model selection: every candidate with its score (empty when the model
  /// was given, select_model false).
  std::vector<SurveyModelScore> model_scores;
  /// Antenna anisotropy (estimate_anisotropy): per anchor (with
  /// anisotropy_anchor_field) and for the tag,
  /// the RMS over all directions of the fitted direction-dependent bias [m],
  /// and how far the data moved its coefficients from their prior: the mean
  /// over the 5 coefficients of 1 - sigma_posterior / sigma_prior (0: the
  /// data say nothing, the field stays at its prior of zero; 1: fully
  /// determined by the data).
  std::vector<double> anisotropy_rms_anchor, anisotropy_observed_anchor;
  double anisotropy_rms_tag{}, anisotropy_observed_tag{};
  std::string solver_summary;
  double solve_seconds{};
};

struct SurveyOutput {
  CalibrationResult result;
  SurveyDiagnostics diagnostics;
};

/// Histogram bin edges of the report [m]: (-inf,-0.5), [-0.5,-0.3), ... [0.5, inf).
inline const std::vector<double> kHistEdges = {-0.5, -0.3, -0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2, 0.3, 0.5};

/// @throws io::InputError when the log has no truth/uwb/anchors, or the
///   anchors are collinear (named file anchors.yaml, field anchors).
SurveyOutput RunSurveyCalibration(const io::FlightLog& log, const SurveyOptions& options);

/// Checks the anchor geometry: throws io::InputError for collinear anchors
/// (fewer than 3 anchors, or the second principal extent below 0.05 m);
/// returns a warning text for coplanar anchors ("" otherwise).
std::string CheckAnchorGeometry(const io::FlightLog& log);

}  // namespace quadsmc::calibration
