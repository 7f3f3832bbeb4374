// Limits that a tuned controller must respect on every scenario of the set.
// Each is g = worst_value / limit - 1 <= 0 (dimensionless, so one tolerance
// fits all); the worst value is the maximum over the scenarios.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "quadsmc/core/simulator.h"

namespace quadsmc::tuning {

enum class ConstraintKind { kMaxTilt, kMaxThrust, kMaxMoment, kMaxSaturation, kMaxOvershoot };
inline constexpr int kNumConstraintKinds = 5;

struct ConstraintLimit {
  ConstraintKind kind{ConstraintKind::kMaxTilt};
  double limit{0.0};  ///< tilt [rad], thrust [multiples of m g], moment [N m], share [-], overshoot [m]
};

/// How constraints reach the optimizer.
enum class ConstraintMode {
  kAuto,     ///< NLopt inequality constraints where the algorithm takes them, else penalties
  kPenalty,  ///< always penalties
};

struct ConstraintSettings {
  std::vector<ConstraintLimit> limits;
  ConstraintMode mode{ConstraintMode::kAuto};
  /// Penalty cost per unit of relative violation: cost + w * sum max(0, g).
  double penalty_weight{10.0};
};

/// "max_tilt_deg", ... as in the config.
std::string ConstraintName(ConstraintKind k);
/// Value of the constrained quantity in a run, in the units of its limit. A
/// diverged run gets 2 x limit-independent sentinel via ConstraintValue().
double ConstrainedQuantity(ConstraintKind k, const SimulationResult& r, double hover_thrust_N);
/// g for a list of per-run quantities (max over runs); a diverged run counts
/// as a violation of 1 + (1 - t_div / T) whatever the quantity.
double ConstraintValue(const ConstraintLimit& c, const std::vector<double>& quantities,
                       const std::vector<double>& divergence_violation);
/// True if the NLopt algorithm accepts inequality constraints.
bool AlgorithmSupportsConstraints(const std::string& algorithm);

}  // namespace quadsmc::tuning
