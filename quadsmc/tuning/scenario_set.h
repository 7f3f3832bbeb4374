// The scenarios one cost evaluation runs: trajectories x disturbance cases x
// seeded Monte-Carlo samples of the vehicle.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/core/scenario.h"

namespace quadsmc::tuning {

struct TrajectoryCase {
  std::string name;
  Trajectory trajectory;
  RigidBodyState initial_state;
  double duration_s{20.0};
  /// From a referenced `state: estimated` scenario: the controller flies on
  /// the estimate of its sensors and estimators.
  StateSource state{StateSource::kTrue};
  EstimationSpec estimation;
  /// Estimated state only: one scenario per sensor seed ("name/seedN"); empty:
  /// the estimation's own seed, one scenario.
  std::vector<std::uint64_t> seeds;
};

struct DisturbanceCase {
  std::string name;
  DisturbanceSpec disturbances;
};

/// Vehicle samples drawn uniformly within +-pct % of the nominal values.
/// Mass and inertia deviations are applied as model steps at t = 0, so the
/// controller keeps the nominal model (true model uncertainty). Drag is part
/// of the controller's model too (NominalModelOf), so a drag deviation moves
/// both; motor thrust limits are scaled when the vehicle has them.
struct MonteCarloSpec {
  int samples{0};               ///< 0: the nominal vehicle only
  bool include_nominal{true};   ///< also run the nominal vehicle when samples > 0
  std::uint64_t seed{1};
  double mass_pct{0.0};
  double inertia_pct{0.0};
  double drag_pct{0.0};
  double motor_limit_pct{0.0};
  /// Motor lag: tau scaled within +-pct % (vehicles with a motor time constant only).
  double motor_time_constant_pct{0.0};
  /// Computation delay: each sample adds 0..N whole control periods, uniformly.
  int computation_delay_extra_periods{0};
};

struct ScenarioSetSpec {
  VehicleParams vehicle;
  LoopRates rates;
  DivergenceLimits divergence;
  std::vector<TrajectoryCase> trajectories;
  std::vector<DisturbanceCase> cases;  ///< empty: one case without disturbances
  MonteCarloSpec monte_carlo;
};

/// One scenario per (trajectory, case, vehicle sample), in that nested order,
/// named "trajectory/case" or "trajectory/case/mcK". Gains are left default;
/// the evaluator sets them.
std::vector<Scenario> BuildScenarioSet(const ScenarioSetSpec& spec);

/// Uniform double in [-1, 1) from a 64-bit Mersenne Twister: the mapping is
/// ours, so the samples do not depend on the standard library's distributions.
double SignedUnit(std::uint64_t seed, int stream, int draw);

}  // namespace quadsmc::tuning
