// The batched engine against the scalar loop and a minimal hand-written
// baseline, in one run so that the ratios hold on a noisy machine:
//   build/bench/batch_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (QUADSMC_BENCH_TARGET below narrows the dispatch).
// Per-lane figures are the counter `per_lane`: CPU time of one batch / lanes (CPU time, not wall
// time, because the development machine is shared and wall time there counts other jobs' work).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#if !defined(QUADSMC_BATCH_STATIC)
#include <hwy/targets.h>
#endif

#include "bench/minimal_baseline.h"
#include "quadsmc/core/batch/batch_simulator.h"
#include "quadsmc/io/scenario_io.h"

namespace {

// The 20 s SMC+SMC helix, lane i with its outer reaching gain scaled by 1 + i/1000
// (lanes that differ, as a tuner's would); lanes first .. first + n - 1 of that set.
std::vector<quadsmc::Scenario> HelixLanes(std::size_t n, std::size_t first = 0) {
  const quadsmc::Scenario helix = quadsmc::io::ReadScenario("helix");
  std::vector<quadsmc::Scenario> v(n, helix);
  for (std::size_t i = 0; i < n; ++i) {
    std::get<quadsmc::SmcGains>(v[i].gains).outer.k *= 1.0 + 1e-3 * double(first + i);
  }
  return v;
}

void BM_BatchHelix20sSmc(benchmark::State& state) {
  const std::vector<quadsmc::Scenario> lanes = HelixLanes(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    std::vector<quadsmc::SimulationResult> r = quadsmc::SimulateBatch(lanes);
    benchmark::DoNotOptimize(r.back().metrics.position[0].iae);
  }
  // Seconds of CPU per lane (printed with an SI prefix: 1.2m = 1.2 ms).
  state.counters["per_lane"] = benchmark::Counter(
      static_cast<double>(lanes.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(quadsmc::BatchTargetName() + " x" + std::to_string(quadsmc::BatchLaneWidth()));
}
BENCHMARK(BM_BatchHelix20sSmc)->Arg(8)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond);

// The last 64 lanes of the batch of 1024 on their own: the same lanes in a small batch, to tell a
// cost that grows with the batch (memory) from one that grows with the lanes' gains (the flights).
void BM_BatchHelix20sSmcLast64Of1024(benchmark::State& state) {
  const std::vector<quadsmc::Scenario> lanes = HelixLanes(64, 960);
  for (auto _ : state) {
    std::vector<quadsmc::SimulationResult> r = quadsmc::SimulateBatch(lanes);
    benchmark::DoNotOptimize(r.back().metrics.position[0].iae);
  }
  state.counters["per_lane"] = benchmark::Counter(
      static_cast<double>(lanes.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(quadsmc::BatchTargetName() + " x" + std::to_string(quadsmc::BatchLaneWidth()));
}
BENCHMARK(BM_BatchHelix20sSmcLast64Of1024)->Unit(benchmark::kMillisecond);

void BM_ScalarHelix20sSmc(benchmark::State& state) {
  const quadsmc::Scenario sc = quadsmc::io::ReadScenario("helix");
  for (auto _ : state) {
    quadsmc::SimulationResult r = quadsmc::Simulate(sc);
    benchmark::DoNotOptimize(r.metrics.position[0].iae);
  }
}
BENCHMARK(BM_ScalarHelix20sSmc)->Unit(benchmark::kMillisecond);

void BM_MinimalBaseline20s(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(quadsmc::bench::MinimalLeePdHelix(20.0));
}
BENCHMARK(BM_MinimalBaseline20s)->Unit(benchmark::kMillisecond);

}  // namespace

// QUADSMC_BENCH_TARGET=AVX2 caps the dispatch at AVX2 (4 lanes), =BASELINE forces the build's
// static baseline target (HWY_SCALAR on plain x86-64, 1 lane): the widths compared on one CPU.
int main(int argc, char** argv) {
#if !defined(QUADSMC_BATCH_STATIC)
  if (const char* cap = std::getenv("QUADSMC_BENCH_TARGET"); cap != nullptr && *cap != '\0') {
    if (std::strcmp(cap, "AVX2") == 0) {
      hwy::SetSupportedTargetsForTest(hwy::SupportedTargets() & ~(HWY_AVX3 | HWY_AVX3_DL));
    } else if (std::strcmp(cap, "BASELINE") == 0) {
      hwy::SetSupportedTargetsForTest(HWY_STATIC_TARGET);
    } else {
      std::fprintf(stderr, "QUADSMC_BENCH_TARGET: AVX2 or BASELINE, not %s\n", cap);
      return 2;
    }
    hwy::GetChosenTarget().Update(hwy::SupportedTargets());
  }
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
