// Distance between two logged closed-loop runs of the same scenario.
#pragma once

#include "quadsmc/core/simulator.h"

namespace quadsmc::firmware {

struct TrajectoryDeviation {
  double max_position_m{0.0};    ///< max over log rows of |p_a - p_b|
  double max_attitude_rad{0.0};  ///< max over log rows of the angle of R_a^T R_b
  long rows_compared{0};
  bool same_length{true};        ///< both logs have the same rows (neither ended early alone)
};

/// Compares the logs row by row (both must be recorded at the same rate).
TrajectoryDeviation CompareTrajectories(const SimulationResult& a, const SimulationResult& b);

}  // namespace quadsmc::firmware
