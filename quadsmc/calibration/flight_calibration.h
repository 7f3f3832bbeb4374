// Flight self-calibration without truth: the tag trajectory (keyframes),
// anchor positions, range bias and IMU biases jointly from IMU factors,
// range factors, anchor-to-anchor ranges and the anchor priors. See
// docs/calibration.md, "Flight self-calibration".
#pragma once

#include <string>
#include <vector>

#include "quadsmc/calibration/calibration_result.h"
#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/calibration/survey_calibration.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

struct FlightOptions {
  double keyframe_dt_s{0.2};  ///< [s] keyframe spacing (rounded to whole IMU samples)
  /// White-noise densities [rad/s/sqrt(Hz)], [m/s^2/sqrt(Hz)]; <= 0: from the
  /// second differences of the whole log (at least the initial rest's when it
  /// is still); the fallbacks below only when that estimate is zero.
  double gyro_noise_density_radps_per_sqrthz{0.0};
  double accel_noise_density_mps2_per_sqrthz{0.0};
  double fallback_gyro_noise_density_radps_per_sqrthz{2e-3};
  double fallback_accel_noise_density_mps2_per_sqrthz{2e-2};
  double initial_static_duration_s{1.0};  ///< [s] used for noise and gyro-bias initialisation
  /// kShared (default) or kNone; kPerAnchor is accepted but see the survey notes.
  BiasModel bias{BiasModel::kShared};
  double anchor_prior_sigma_scale{1.0};
  /// Estimate a correction dtag_B to the lever arm of log.yaml (the tag's
  /// apparent ranging centre), with a zero-mean prior [m] (<= 0: no prior).
  /// Off by default: without truth it trades with the attitude and did not
  /// improve the anchors on the real data (docs/calibration.md).
  bool estimate_tag_offset{false};
  double tag_offset_prior_sigma_m{0.2};
  RobustLoss loss{RobustLoss::kHuber};
  double loss_scale_sigmas{1.5};
  double range_sigma_m{0.0};  ///< [m]; <= 0: estimated (two passes, as the survey)
  /// With an estimated range sigma: each anchor's ranges weighted by the robust
  /// sigma of its own residuals (an anchor with fewer than 50 ranges keeps the
  /// common one); false: one sigma for all anchors.
  bool per_anchor_range_sigma{true};
  double outlier_sigmas{3.0};
  /// Widen each anchor's sigmas by sqrt(tau_a), tau_a the integrated
  /// autocorrelation time of its range residuals (n / tau_a independent
  /// ranges); false: white residuals assumed.
  bool correlated_residuals{true};
  int max_iterations{60};
  int num_threads{2};
  /// Choose the range model (bias none / shared / per anchor, with and
  /// without the tag offset) by an information criterion over the candidates
  /// of FlightModelCandidates (docs/calibration.md, "Flight model
  /// selection"); the chosen one replaces `bias` and `estimate_tag_offset`.
  /// false (the default): the model is `bias` and `estimate_tag_offset` as
  /// given. Off by default because on the real filtering2 log it picks shared
  /// bias + tag offset, which lands the anchors no closer to the survey than
  /// the shared bias alone (19.4 against 19.3 cm mean after alignment).
  bool select_model{false};
  /// [s] the longest part of the log solved as one problem. A longer log is cut
  /// into equal windows of at most this length (none under 150 keyframes),
  /// solved in time order, each with the calibration posterior of the windows
  /// before it as its prior (docs/calibration.md, "Long logs"): memory is that
  /// of one window. <= 0: the whole log as one problem.
  double window_s{300.0};
};

/// One candidate range model of the flight and its score.
struct FlightModelScore {
  BiasModel bias{BiasModel::kShared};
  bool tag_offset{};
  int n_parameters{};  ///< range-model parameters (biases + tag offset)
  /// Robust range cost (Ceres units, 1/2 sum rho) at the common range sigma,
  /// and the cost of everything else (IMU factors, priors, anchor-to-anchor ranges) [1].
  double range_cost{}, other_cost{};
  /// 2 (range_cost / tau + other_cost) + n_parameters ln(n_ranges / tau),
  /// tau the mean autocorrelation time of the range residuals; lower is better [1].
  double score{};
  double range_sigma_m{};  ///< 1.4826 MAD of this model's range residuals [m]
  bool chosen{};
};

/// The flight's candidates in order of preference (a later one replaces the
/// choice only with a score lower by more than 10): shared bias, no bias, the
/// same with the tag offset. Per-anchor biases are not candidates (without
/// truth they trade against the anchors' distances); `bias` can force them.
std::vector<FlightModelScore> FlightModelCandidates(int n_anchors);

/// One window of a long log (the whole log when it fits in one).
struct FlightWindow {
  double t0_s{}, t1_s{};  ///< ranges in [t0, t1) [s]
  int n_keyframes{}, n_ranges{};
  double range_sigma_used_m{}, residual_sigma_m{};  ///< [m]
  std::string solver_summary;
};

struct FlightDiagnostics {
  int n_keyframes{};
  int n_ranges_used{};
  int n_ranges_dropped{};  ///< outside the IMU span
  double gyro_noise_density_radps_per_sqrthz{}, accel_noise_density_mps2_per_sqrthz{};
  double range_sigma_used{};  ///< [m] the common range sigma of the last pass
  std::vector<double> range_sigma_per_anchor;  ///< [m] what each anchor's ranges were weighted with
  ResidualStats before, after;  ///< range residuals at the initial guess / solution
  std::vector<int> outliers_per_anchor;
  std::vector<double> autocorrelation_time;  ///< per anchor, of its range residuals (1: white)
  /// Model selection: every candidate with its score (empty when the model was given).
  std::vector<FlightModelScore> model_scores;
  std::string solver_summary;  ///< of the last window
  std::vector<FlightWindow> windows;
  double solve_seconds{};
  /// Keyframe trajectory (times [s], positions [m]), for evaluation.
  std::vector<double> keyframe_t;
  std::vector<Eigen::Vector3d> keyframe_p_WB;
};

struct FlightOutput {
  CalibrationResult result;
  FlightDiagnostics diagnostics;
};

/// @throws io::InputError when imu.csv, uwb.csv or anchors.yaml are missing,
///   anchors are collinear, or too few ranges overlap the IMU.
FlightOutput RunFlightCalibration(const io::FlightLog& log, const FlightOptions& options);

}  // namespace quadsmc::calibration
