// The hover-step scenario of the actuator-dynamics tests: hover at (0, 0, 1) m,
// then a 0.2 m step along x at t = 0.5 s, so pitch is the excited axis.
#pragma once

#include "quadsmc/core/scenario.h"

namespace quadsmc::test {

/// The step scenario on vehicle `v` with gains `gains`, simulated for `duration_s`.
inline Scenario HoverStepScenario(const VehicleParams& v, const ControllerGains& gains, double duration_s) {
  Scenario s;
  s.vehicle = v;
  s.gains = gains;
  HoverStepTrajectory h;
  h.p0_W = Vec3d(0, 0, 1);
  h.p1_W = Vec3d(0.2, 0, 1);
  h.t_step_s = 0.5;
  s.trajectory = Trajectory(h);
  s.initial_state.p_WB = h.p0_W;
  s.duration_s = duration_s;
  return s;
}

}  // namespace quadsmc::test
