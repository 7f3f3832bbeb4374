#include "quadsmc/calibration/calibrate_command.h"

#include <filesystem>
#include <ostream>
#include <sstream>

namespace quadsmc::calibration {
namespace {

namespace fs = std::filesystem;

std::string PickMethod(const CalibrateOptions& o) {
  if (!o.method.empty() && o.method != "auto") {
    if (o.method == "survey" || o.method == "imu-static" || o.method == "flight") return o.method;
    throw io::InputError("--method", 0, "method",
                         "unknown method '" + o.method + "' (expected auto, survey, imu-static or flight)");
  }
  const fs::path d(o.log_dir);
  const bool uwb = fs::exists(d / "uwb.csv"), truth = fs::exists(d / "truth.csv"), imu = fs::exists(d / "imu.csv");
  if (uwb && truth) return "survey";
  if (uwb && imu) return "flight";
  if (uwb) {
    throw io::InputError(o.log_dir + "/truth.csv", 0, "",
                         "missing: uwb.csv without truth.csv needs imu.csv (flight self-calibration)");
  }
  if (imu) return "imu-static";
  throw io::InputError(o.log_dir, 0, "", "flight-log folder holds neither imu.csv nor uwb.csv");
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
  const io::FlightLog log = io::ReadFlightLog(o.log_dir);
  CalibrationResult result;
  if (method == "survey") {
    result = RunSurveyCalibration(log, o.survey).result;
  } else if (method == "flight") {
    result = RunFlightCalibration(log, o.flight).result;
  } else {
    result = RunImuStaticCalibration(log, o.imu_static).result;
  }
  CalibrateSummary s;
  s.method = method;
  s.out_path = o.out_path;
  s.report_path = o.report_path.empty() ? DefaultReportPath(o.out_path) : o.report_path;
  s.warnings = result.warnings;
  WriteFilesAtomic({{s.out_path, CalibrationYaml(result)}, {s.report_path, result.report_markdown}});
  return s;
}

int RunCalibrateCommand(const CalibrateOptions& o, std::ostream& out, std::ostream& err) {
  try {
    const CalibrateSummary s = RunCalibrate(o);
    out << "calibrate (" << s.method << "): wrote " << s.out_path << " and " << s.report_path << "\n";
    for (const auto& w : s.warnings) out << "warning: " << w << "\n";
    return 0;
  } catch (const io::InputError& e) {
    err << "error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace quadsmc::calibration
