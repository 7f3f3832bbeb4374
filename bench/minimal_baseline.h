// The yardstick of the batch benchmarks: the smallest closed loop that still
// flies the helix. A rigid body on SO(3), Lee's PD + PD law (fixed heading, no
// feedforward rates) and a hand-written RK4 at 1 kHz, in plain doubles, nothing
// else: no motor model, no metrics, no divergence checks, no reference
// derivatives beyond acceleration. Its time on the same machine in the same run
// turns every figure into a ratio that survives a noisy, shared machine.
#pragma once

#include <cmath>

namespace quadsmc::bench {

/// Flies the 20 s helix (radius 1 m, 1 rad/s, climbing 0.2 m/s) with a 2 kg,
/// unit-inertia body; returns the final x position [m] (so the work is kept).
double MinimalLeePdHelix(double duration_s);

}  // namespace quadsmc::bench
