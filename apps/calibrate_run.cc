#include "apps/calibrate_run.h"

#include <filesystem>

#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/text_file.h"

namespace quadsmc::apps {
namespace {

namespace fs = std::filesystem;

std::string PickMethod(const CalibrateOptions& o) {
  if (!o.method.empty() && o.method != "auto") {
    if (o.method == "survey" || o.method == "imu-static" || o.method == "flight" || o.method == "vehicle") {
      return o.method;
    }
    throw io::InputError("--method", 0, "method",
                         "unknown method '" + o.method + "' (expected auto, survey, imu-static, flight or vehicle)");
  }
  const fs::path d(o.log_dir);
  const bool uwb = io::PathExists(d / "uwb.csv"), truth = io::PathExists(d / "truth.csv"), imu = io::PathExists(d / "imu.csv");
  if (io::PathExists(d / "motors.csv") && imu && truth) return "vehicle";
  if (uwb && truth) return "survey";
  if (uwb && imu) return "flight";
  if (uwb) {
    throw io::InputError(o.log_dir + "/truth.csv", 0, "",
                         "missing: uwb.csv without truth.csv needs imu.csv (flight self-calibration)");
  }
  if (imu) return "imu-static";
  throw io::InputError(o.log_dir, 0, "", "flight-log folder holds neither imu.csv nor uwb.csv");
}

// The files each method reads; the others are still checked, but not held
// (the IMU rows of a 1 h survey log would be most of its memory).
io::FlightLogParts PartsOf(const std::string& method) {
  io::FlightLogParts keep;
  keep.imu = method != "survey";
  keep.uwb = method == "survey" || method == "flight";
  keep.truth = method == "survey" || method == "vehicle";
  keep.anchor_ranges = method == "flight";
  keep.motors = method == "vehicle";
  return keep;
}

std::string DefaultReportPath(const std::string& out) {
  fs::path p(out);
  if (p.extension() == ".yaml" || p.extension() == ".yml") p.replace_extension();
  return p.string() + ".report.md";
}

}  // namespace

BiasModel ParseBiasModel(const std::string& text, const std::string& flag) {
  if (text == "none") return BiasModel::kNone;
  if (text == "shared") return BiasModel::kShared;
  if (text == "per-anchor") return BiasModel::kPerAnchor;
  throw io::InputError(flag, 0, flag, "unknown value '" + text + "' (expected none, shared or per-anchor)");
}

RobustLoss ParseRobustLoss(const std::string& text, const std::string& flag) {
  if (text == "none") return RobustLoss::kNone;
  if (text == "huber") return RobustLoss::kHuber;
  if (text == "cauchy") return RobustLoss::kCauchy;
  throw io::InputError(flag, 0, flag, "unknown value '" + text + "' (expected none, huber or cauchy)");
}

CalibrateSummary RunCalibrate(const CalibrateOptions& o) {
  if (o.out_path.empty()) throw io::InputError("--out", 0, "out", "an output path is required");
  const std::string method = PickMethod(o);
  const io::FlightLog log = io::ReadFlightLog(o.log_dir, PartsOf(method));
  CalibrateSummary s;
  s.method = method;
  s.out_path = o.out_path;
  s.report_path = o.report_path.empty() ? DefaultReportPath(o.out_path) : o.report_path;
  if (method == "vehicle") {
    const calibration::VehicleIdentification id = calibration::RunVehicleIdentification(log, o.vehicle);
    s.warnings = id.warnings;
    io::WriteFilesAtomic(
        {{s.report_path, id.report_markdown}, {s.out_path, calibration::VehicleIdentificationYaml(id)}});
    return s;
  }
  calibration::CalibrationResult result;
  if (method == "survey") {
    result = calibration::RunSurveyCalibration(log, o.survey).result;
  } else if (method == "flight") {
    result = calibration::RunFlightCalibration(log, o.flight).result;
  } else {
    result = calibration::RunImuStaticCalibration(log, o.imu_static).result;
  }
  s.warnings = result.warnings;
  io::WriteFilesAtomic({{s.report_path, result.report_markdown}, {s.out_path, calibration::CalibrationYaml(result)}});
  return s;
}

}  // namespace quadsmc::apps
