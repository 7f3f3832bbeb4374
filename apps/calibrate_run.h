// `quadsmc calibrate`: what the command does, apart from its flags
// (apps/calibrate_command.cc maps them onto CalibrateOptions; main() turns
// exceptions into exit codes).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "quadsmc/calibration/flight_calibration.h"
#include "quadsmc/calibration/imu_static_calibration.h"
#include "quadsmc/calibration/survey_calibration.h"
#include "quadsmc/calibration/vehicle_identification.h"

namespace quadsmc::apps {

using calibration::BiasModel;
using calibration::RobustLoss;

struct CalibrateOptions {
  std::string log_dir;   ///< flight-log folder (docs/calibration.md)
  std::string out_path;  ///< calibration YAML (docs/calibration.md)
  /// "" or "auto": vehicle when the folder has motors.csv, imu.csv and
  /// truth.csv, else survey when it has uwb.csv and truth.csv, flight
  /// when it has uwb.csv and imu.csv but no truth.csv, imu-static when it has
  /// imu.csv but no uwb.csv; or "survey", "imu-static", "flight", "vehicle"
  /// (which writes a vehicle YAML instead of a calibration YAML).
  std::string method;
  /// Markdown report; "" = next to the output: <out without .yaml>.report.md
  std::string report_path;
  calibration::SurveyOptions survey;
  calibration::ImuStaticOptions imu_static;
  calibration::FlightOptions flight;
  calibration::VehicleIdOptions vehicle;
};

struct CalibrateSummary {
  std::string method;
  std::string out_path;
  std::string report_path;
  std::vector<std::string> warnings;
};

/// Reads the log, runs the selected problem, writes the report and then the
/// YAML, each by write-then-rename (the YAML, the main output, appears last:
/// when it is there, the report is too). Missing parent folders are created.
/// @throws io::InputError on bad input (one line naming file, line, field);
///   std::runtime_error on other failures. Nothing is written on failure.
CalibrateSummary RunCalibrate(const CalibrateOptions& options);

/// "none" | "shared" | "per-anchor" (for a --bias flag).
/// @throws io::InputError naming `flag`.
BiasModel ParseBiasModel(const std::string& text, const std::string& flag = "--bias");
/// "none" | "huber" | "cauchy".
RobustLoss ParseRobustLoss(const std::string& text, const std::string& flag = "--loss");

}  // namespace quadsmc::apps
