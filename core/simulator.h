// The closed loop: plant + multi-rate zero-order-hold cascade controller.
// This is the product's hot loop: no heap allocation, no virtual dispatch and
// no I/O per step (the log buffer is reserved before the run).
#pragma once

#include <string>
#include <vector>

#include "core/metrics.h"
#include "core/scenario.h"

namespace quadsmc {

/// One row of the fixed-rate log.
struct LogRow {
  double t{0.0};
  Vec3d p_WB{Vec3d::Zero()}, p_d{Vec3d::Zero()}, v_WB_W{Vec3d::Zero()};
  Vec3d e_p{Vec3d::Zero()}, e_R{Vec3d::Zero()}, e_w{Vec3d::Zero()};
  Vec3d s_outer{Vec3d::Zero()}, s_inner{Vec3d::Zero()};
  Eigen::Vector4d q_WB{1, 0, 0, 0};  ///< w, x, y, z
  Vec4d u{Vec4d::Zero()};              ///< applied (T, M_B)
  Vec4d motor_thrusts_N{Vec4d::Zero()};
  double tilt_rad{0.0};
  bool saturated{false};
};

struct SimulationOptions {
  bool record_log{false};
  double log_rate_hz{100.0};
  /// Re-project R_WB onto SO(3) once per outer period (off only to measure drift).
  bool reorthonormalise{true};
};

struct SimulationResult {
  bool diverged{false};
  double diverged_at_s{0.0};
  std::string divergence_reason;
  double planned_duration_s{0.0};
  RunMetrics metrics;
  RigidBodyState final_state;
  std::vector<LogRow> log;
};

/// Runs a validated scenario. Never throws for a diverging run; it ends early
/// with diverged = true. Throws std::invalid_argument for an invalid scenario.
SimulationResult Simulate(const Scenario& scenario, const SimulationOptions& options = {});

}  // namespace quadsmc
