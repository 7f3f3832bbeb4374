#include "quadsmc/tuning/constraints.h"

#include <algorithm>
#include <cmath>

namespace quadsmc::tuning {

std::string ConstraintName(ConstraintKind k) {
  switch (k) {
    case ConstraintKind::kMaxTilt: return "max_tilt_deg";
    case ConstraintKind::kMaxThrust: return "max_thrust_ratio";
    case ConstraintKind::kMaxMoment: return "max_moment_Nm";
    case ConstraintKind::kMaxSaturation: return "max_saturation_share";
    case ConstraintKind::kMaxOvershoot: return "max_overshoot_m";
  }
  return "?";
}

double ConstrainedQuantity(ConstraintKind k, const SimulationResult& r, double hover_thrust_N) {
  const RunMetrics& m = r.metrics;
  switch (k) {
    case ConstraintKind::kMaxTilt: return m.max_tilt_rad;
    case ConstraintKind::kMaxThrust: return m.inputs[0].max_abs / hover_thrust_N;
    case ConstraintKind::kMaxMoment: return std::max({m.inputs[1].max_abs, m.inputs[2].max_abs, m.inputs[3].max_abs});
    case ConstraintKind::kMaxSaturation: return m.motor_saturation_share;
    case ConstraintKind::kMaxOvershoot:
      return std::max({m.position[0].overshoot, m.position[1].overshoot, m.position[2].overshoot});
  }
  return 0.0;
}

double ConstraintValue(const ConstraintLimit& c, const std::vector<double>& q, const std::vector<double>& div) {
  double g = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double gi = div[i] > 0.0 ? div[i] : q[i] / c.limit - 1.0;
    g = std::max(g, gi);
  }
  return std::isfinite(g) ? g : -1.0;
}

bool AlgorithmSupportsConstraints(const std::string& a) {
  // NLopt 2.7 algorithms with inequality constraints (derivative-free or global ones we can drive).
  return a == "GN_ISRES" || a == "LN_COBYLA" || a == "GN_ORIG_DIRECT" || a == "GN_ORIG_DIRECT_L" ||
         a == "GN_AGS" || a == "AUGLAG" || a == "AUGLAG_EQ";
}

}  // namespace quadsmc::tuning
