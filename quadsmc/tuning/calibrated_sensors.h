// A calibration result (io::CalibrationFile, what `quadsmc calibrate` writes)
// applied to the simulated sensors and estimator of an estimated-state
// scenario, so that gains are tuned on the user's anchors, range noise and
// IMU instead of the defaults typed into a scenario.
#pragma once

#include <string>

#include "quadsmc/core/estimation/estimation_spec.h"
#include "quadsmc/io/calibration_file.h"

namespace quadsmc::tuning {

/// `estimation` with what `calibration` measured. Each section replaces only
/// what the file holds; what it leaves out stays as in `estimation`:
/// - anchors: ids, positions and per-anchor range biases (the estimator knows
///   them, as a firmware with this calibration does); an anchor without a
///   range bias has none.
/// - range_model.residual_sigma_m: the range noise of the simulated UWB and
///   the noise the range KF, the multilateration and the EKF assume;
///   range_model.tag_offset_B_m: the tag's lever arm;
///   range_model.tag_anisotropy_B_m: the tag antenna's direction-dependent
///   bias, in the simulated ranges and in the EKF's range model alike.
/// - imu.*_bias_sigma: the firmware removes the calibrated biases, so the
///   sensor's turn-on bias is drawn from the residual 1-sigma of the
///   calibration (the largest axis), seeded as before.
/// The result is checked with ValidateEstimation by the caller.
EstimationSpec WithCalibration(EstimationSpec estimation, const io::CalibrationFile& calibration);

/// The field of the calibration file that a ValidateEstimation message about
/// a calibrated spec goes back to ("anchors", "range_model", "imu"), for error lines.
std::string CalibrationFieldOf(const std::string& validation_message);

}  // namespace quadsmc::tuning
