// `quadsmc calibrate`: the command-line-independent logic. apps/ maps its
// flags onto CalibrateOptions and calls RunCalibrateCommand.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "quadsmc/calibration/flight_calibration.h"
#include "quadsmc/calibration/imu_static_calibration.h"
#include "quadsmc/calibration/survey_calibration.h"

namespace quadsmc::calibration {

struct CalibrateOptions {
  std::string log_dir;   ///< flight-log folder (INTERFACES.md section 1)
  std::string out_path;  ///< calibration YAML (INTERFACES.md section 2)
  /// "" or "auto": survey when the folder has uwb.csv and truth.csv, flight
  /// when it has uwb.csv and imu.csv but no truth.csv, imu-static when it has
  /// imu.csv but no uwb.csv; or "survey", "imu-static", "flight".
  std::string method;
  /// Markdown report; "" = next to the output: <out without .yaml>.report.md
  std::string report_path;
  SurveyOptions survey;
  ImuStaticOptions imu_static;
  FlightOptions flight;
};

struct CalibrateSummary {
  std::string method;
  std::string out_path;
  std::string report_path;
  std::vector<std::string> warnings;
};

/// Reads the log, runs the selected problem, writes the YAML and the report
/// atomically (both or neither).
/// @throws io::InputError on bad input (one line naming file, line, field);
///   std::runtime_error on other failures. Nothing is written on failure.
CalibrateSummary RunCalibrate(const CalibrateOptions& options);

/// RunCalibrate with the errors turned into exit codes: 0 success (summary
/// and warnings on `out`), 1 bad input, 2 other failure (one line on `err`).
int RunCalibrateCommand(const CalibrateOptions& options, std::ostream& out, std::ostream& err);

/// "none" | "shared" | "per-anchor" (for a --bias flag).
/// @throws io::InputError naming `flag`.
BiasModel ParseBiasModel(const std::string& text, const std::string& flag = "--bias");
/// "none" | "huber" | "cauchy".
RobustLoss ParseRobustLoss(const std::string& text, const std::string& flag = "--loss");

}  // namespace quadsmc::calibration
