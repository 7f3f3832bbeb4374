// The tuner's hot loop: one 20 s closed-loop run. Run with
//   build/bench/simulator_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/scenario_io.h"

namespace {

// 20 s helix, SMC+SMC, RK4 at 1 kHz, outer loop at 100 Hz, metrics on, log off.
void BM_Helix20sSmc(benchmark::State& state) {
  const quadsmc::Scenario sc = quadsmc::io::ReadScenario("helix");
  for (auto _ : state) {
    quadsmc::SimulationResult r = quadsmc::Simulate(sc);
    benchmark::DoNotOptimize(r.metrics.position[0].iae);
  }
  state.counters["plant_steps"] = static_cast<double>(sc.duration_s * sc.rates.inner_hz);
}
BENCHMARK(BM_Helix20sSmc)->Unit(benchmark::kMillisecond);

// The same run with the metrics a tuning cost reads (SimulationOptions::error_distribution_metrics off).
void BM_Helix20sSmcCostMetrics(benchmark::State& state) {
  const quadsmc::Scenario sc = quadsmc::io::ReadScenario("helix");
  quadsmc::SimulationOptions options;
  options.error_distribution_metrics = false;
  for (auto _ : state) {
    quadsmc::SimulationResult r = quadsmc::Simulate(sc, options);
    benchmark::DoNotOptimize(r.metrics.position[0].iae);
  }
}
BENCHMARK(BM_Helix20sSmcCostMetrics)->Unit(benchmark::kMillisecond);

void BM_Helix20sPd(benchmark::State& state) {
  quadsmc::Scenario sc = quadsmc::io::ReadScenario("helix");
  sc.gains = quadsmc::PdGains{};
  for (auto _ : state) {
    quadsmc::SimulationResult r = quadsmc::Simulate(sc);
    benchmark::DoNotOptimize(r.metrics.position[0].iae);
  }
}
BENCHMARK(BM_Helix20sPd)->Unit(benchmark::kMillisecond);

// Case 1 adds model steps; Case 2 adds time-varying force and torque in every derivative call.
void BM_HelixCase2Smc(benchmark::State& state) {
  const quadsmc::Scenario sc = quadsmc::io::ReadScenario("helix_case2");
  for (auto _ : state) {
    quadsmc::SimulationResult r = quadsmc::Simulate(sc);
    benchmark::DoNotOptimize(r.metrics.position[0].iae);
  }
}
BENCHMARK(BM_HelixCase2Smc)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
