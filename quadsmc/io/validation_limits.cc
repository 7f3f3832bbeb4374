#include "quadsmc/io/validation_limits.h"

#include <cmath>
#include <cstdio>

#include "quadsmc/io/scenario_writer.h"

namespace quadsmc::io {
namespace {

std::string ThreeDigits(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace

ValidationLimits ParseValidationLimits(YamlMap& m, const ValidationLimits& d) {
  ValidationLimits l;
  l.max_position_rms_last_half_m = m.GetPositive("max_position_rms_last_half_m", d.max_position_rms_last_half_m);
  l.max_attitude_rms_last_half = m.GetPositive("max_attitude_rms_last_half", d.max_attitude_rms_last_half);
  l.max_tilt_rad =
      m.Has("max_tilt_deg") ? m.GetPositive("max_tilt_deg") * M_PI / 180.0 : (m.Ignore("max_tilt_deg"), d.max_tilt_rad);
  m.Finish();
  return l;
}

void EmitValidationLimits(YAML::Emitter& y, const ValidationLimits& l) {
  y << YAML::BeginMap;
  y << YAML::Key << "max_position_rms_last_half_m" << YAML::Value << ExactNumber(l.max_position_rms_last_half_m);
  y << YAML::Key << "max_attitude_rms_last_half" << YAML::Value << ExactNumber(l.max_attitude_rms_last_half);
  // 15 digits: a limit given in degrees (X pi / 180) reads back as X, so the
  // re-read radians equal the original (rad -> deg -> rad at 17 digits can end 1 ulp off, "59.99999999999999").
  char deg[32];
  std::snprintf(deg, sizeof deg, "%.15g", l.max_tilt_rad * 180.0 / M_PI);
  y << YAML::Key << "max_tilt_deg" << YAML::Value << std::string(deg);
  y << YAML::EndMap;
}

double PositionRmsLastHalf(const RunMetrics& m) {
  return std::hypot(m.position[0].rms_last_half, m.position[1].rms_last_half, m.position[2].rms_last_half);
}

std::vector<std::string> LimitProblems(const RunMetrics& m, const ValidationLimits& l) {
  std::vector<std::string> p;
  const double pos = PositionRmsLastHalf(m);
  // Negated comparisons: a NaN (a run too short for a late half) breaks the limit.
  if (!(pos <= l.max_position_rms_last_half_m)) {
    p.push_back("late position RMS " + ThreeDigits(pos) + " m exceeds " + ThreeDigits(l.max_position_rms_last_half_m) +
                " m");
  }
  if (!(m.attitude_error_rms_last_half <= l.max_attitude_rms_last_half)) {
    p.push_back("late attitude error RMS " + ThreeDigits(m.attitude_error_rms_last_half) + " exceeds " +
                ThreeDigits(l.max_attitude_rms_last_half) + " (limit cycle?)");
  }
  if (!(m.max_tilt_rad <= l.max_tilt_rad)) {
    p.push_back("max tilt " + ThreeDigits(m.max_tilt_rad * 180.0 / M_PI) + " deg exceeds " +
                ThreeDigits(l.max_tilt_rad * 180.0 / M_PI) + " deg");
  }
  return p;
}

}  // namespace quadsmc::io
