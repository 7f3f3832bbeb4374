// A perfect-state trajectory case of a tuning scenario set, for tests that
// build a ScenarioSetSpec by hand.
#pragma once

#include <string>

#include "quadsmc/tuning/scenario_set.h"

namespace quadsmc::tuning::test_support {

inline TrajectoryCase Case(const std::string& name, const Trajectory& trajectory, double duration_s) {
  TrajectoryCase tc;
  tc.name = name;
  tc.trajectory = trajectory;
  tc.duration_s = duration_s;
  return tc;
}

}  // namespace quadsmc::tuning::test_support
