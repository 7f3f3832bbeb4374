// Cost evaluations per second of the tuner on the embedded default training set
// (9 runs of 20 s: helix, circle, rectangle x nominal, Case 1, Case 2), with 1
// and 2 threads. One evaluation = every scenario simulated once + the reduction.
#include <benchmark/benchmark.h>

#include "quadsmc/tuning/evaluator.h"
#include "quadsmc/tuning/scenario_set.h"
#include "quadsmc/tuning/tuning_config.h"

namespace {

void BM_DefaultSetEvaluation(benchmark::State& state) {
  using namespace quadsmc::tuning;
  const TuningConfig c = ReadTuningConfig("");
  const Evaluator ev(BuildScenarioSet(c.training), c.cost, c.constraints, c.reference, static_cast<int>(state.range(0)));
  double sink = 0.0;
  for (auto _ : state) {
    const Evaluation e = ev.Evaluate(c.start);
    sink += e.penalised;
    benchmark::DoNotOptimize(sink);
  }
  state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["scenarios"] = static_cast<double>(ev.scenarios().size());
}
// Real time: the work runs on TBB worker threads, not the benchmark's own thread.
BENCHMARK(BM_DefaultSetEvaluation)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
