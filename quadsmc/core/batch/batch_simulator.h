// The batched closed loop: many true-state scenarios that share their rates,
// duration and integrator run in lock-step SIMD lanes (docs/batch.md).
//
// A lane's result does not depend on which scenarios share its batch, on the
// batch size or on the SIMD width; it agrees with Simulate() to 1e-9 relative
// on every metric (tests/core/batch_test.cc).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "quadsmc/core/simulator.h"

namespace quadsmc {

/// "" when `scenario` (valid) can run in a batch lane, else why not, as a
/// sentence. Callers run such scenarios with Simulate().
std::string BatchUnsupportedReason(const Scenario& scenario);

/// "" when `a` and `b` can share one batch (same rates, duration and
/// integrator), else the first difference.
std::string BatchIncompatibility(const Scenario& a, const Scenario& b);

/// Runs every scenario in lanes of the widest SIMD target the CPU offers and
/// returns one result per scenario, in order (no log: the batch records
/// metrics, divergence and the final state only). A diverging lane is masked
/// and reported with its time and reason; the others go on. Throws
/// std::invalid_argument for an invalid scenario, one BatchUnsupportedReason
/// rejects, or two that BatchIncompatibility separates.
std::vector<SimulationResult> SimulateBatch(std::span<const Scenario> scenarios);

/// The SIMD target the batch runs on ("AVX3", "AVX2", "SSE4", "EMU128", ...).
std::string BatchTargetName();

/// Scenarios per SIMD vector on that target (8 with AVX-512, 4 with AVX2).
std::size_t BatchLaneWidth();

}  // namespace quadsmc
