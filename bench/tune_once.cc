// One cost evaluation of the embedded default tune, by controller and set, for
// callgrind instruction counts and a per-evaluation CPU profile (docs/BENCHMARKS.md):
//   tune_once train|valid smc|pd|pid [repeats]
// Runs on one thread; prints the penalised cost (so that a change which moves
// the numbers shows) and the thread CPU time per evaluation.
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "quadsmc/tuning/evaluator.h"
#include "quadsmc/tuning/scenario_set.h"
#include "quadsmc/tuning/tuning_config.h"

namespace {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace quadsmc::tuning;
  if (argc < 3) {
    std::fprintf(stderr, "usage: tune_once train|valid smc|pd|pid [repeats]\n");
    return 2;
  }
  const std::string set = argv[1], kind = argv[2];
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 1;
  const TuningConfig c = ReadTuningConfig("");
  quadsmc::ControllerGains gains = c.start;
  for (const ContenderConfig& k : c.compare.contenders) {
    if (k.controller == kind) gains = k.start;
  }
  const Evaluator ev(BuildScenarioSet(set == "valid" ? c.validation : c.training), c.cost, c.constraints, c.reference,
                     1);
  const double t0 = ThreadCpuSeconds();
  double penalised = 0.0;
  for (int r = 0; r < repeats; ++r) penalised = ev.Evaluate(gains).penalised;
  const double dt = ThreadCpuSeconds() - t0;
  std::printf("%s %s: %zu runs, penalised %.9g, %.2f ms CPU per evaluation\n", set.c_str(), kind.c_str(),
              ev.scenarios().size(), penalised, 1e3 * dt / repeats);
  return 0;
}
