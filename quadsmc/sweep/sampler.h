// Sample i of a sweep: its drawn values and the scenario that runs it. Every
// draw is a pure function of (seed, i, slot), so sample i is the same whatever
// the sample count, thread count or number of processes.
#pragma once

#include <cstdint>
#include <vector>

#include "quadsmc/core/scenario.h"
#include "quadsmc/sweep/sweep_config.h"

namespace quadsmc::sweep {

struct SampleDraw {
  long index{0};
  int base{0};                 ///< index into SweepConfig::scenarios (i mod B)
  std::vector<double> values;  ///< one per SweepConfig::inputs, in the input's own unit
  std::uint64_t gust_seed{0};
  std::uint64_t sensor_seed{0};
};

/// Maps a unit draw u in [-1, 1) (and a second one for the normal) to the distribution.
double DrawFrom(const Distribution& d, double u0, double u1);

SampleDraw DrawSample(const SweepConfig& c, long index);

/// The base scenario with the draw applied (docs/sweep.md, "What varies").
Scenario BuildSampleScenario(const SweepConfig& c, const SampleDraw& d);

}  // namespace quadsmc::sweep
