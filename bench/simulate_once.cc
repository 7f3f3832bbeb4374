// One Simulate() per built-in scenario named on the command line, for instruction counts:
//   valgrind --tool=callgrind --toggle-collect='quadsmc::Simulate(*' build/bench/simulate_once helix
// (callgrind's "Collected" line is the count inside Simulate()). After the scenario: `pd` flies PD + PD,
// `cost` skips the metrics a tuning cost does not read (SimulationOptions::error_distribution_metrics),
// `baseline` takes the baseline x86-64 build of the hot loops on a CPU with AVX2 (quadsmc/core/cpu_dispatch.h).
// With --dump it prints every metric of every built-in scenario under both controllers to 17 digits, to
// compare two builds (bench/compare_dump.py BEFORE AFTER gives the largest relative change).
#include <cstdio>
#include <string>

#include "quadsmc/core/cpu_dispatch.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/scenario_io.h"

namespace {

void Dump(const std::string& name, const quadsmc::SimulationResult& r) {
  const quadsmc::RunMetrics& m = r.metrics;
  std::printf("%s diverged %d at %.17g\n", name.c_str(), r.diverged ? 1 : 0, r.diverged_at_s);
  for (int i = 0; i < 3; ++i) {
    for (const auto* e : {&m.position[i], &m.attitude[i]}) {
      std::printf("%s %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", name.c_str(), e->iae, e->ise,
                  e->mae, e->rms_last_half, e->overshoot, e->settling_time_s, e->min, e->max, e->share_within_band,
                  e->std_dev);
    }
  }
  for (const auto& in : m.inputs) std::printf("%s %.17g %.17g %.17g\n", name.c_str(), in.isci, in.max_abs, in.chattering);
  std::printf("%s %.17g %.17g %.17g %.17g\n", name.c_str(), m.attitude_error_rms_last_half, m.max_tilt_rad,
              m.motor_saturation_share, m.duration_s);
  const auto& x = r.final_state;
  std::printf("%s %.17g %.17g %.17g %.17g %.17g %.17g\n", name.c_str(), x.p_WB[0], x.p_WB[1], x.p_WB[2], x.R_WB(0, 1),
              x.w_WB_B[0], x.v_WB_W[2]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: simulate_once SCENARIO [pd] [cost] [baseline] | --dump [baseline]\n");
    return 2;
  }
  if (std::string(argv[1]) == "--dump") {
    if (argc > 2 && std::string(argv[2]) == "baseline") quadsmc::SetAvx2Allowed(false);
    for (const std::string& name : quadsmc::io::EmbeddedNames("scenarios")) {
      quadsmc::Scenario sc = quadsmc::io::ReadScenario(name);
      sc.state = quadsmc::StateSource::kTrue;
      Dump(name, quadsmc::Simulate(sc));
      const bool smc = std::holds_alternative<quadsmc::SmcGains>(sc.gains);
      sc.gains = smc ? quadsmc::ControllerGains(quadsmc::PdGains{}) : quadsmc::ControllerGains(quadsmc::SmcGains{});
      Dump(name + (smc ? "/pd" : "/smc"), quadsmc::Simulate(sc));
    }
    return 0;
  }
  quadsmc::Scenario sc = quadsmc::io::ReadScenario(argv[1]);
  quadsmc::SimulationOptions options;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "pd") {
      sc.gains = quadsmc::PdGains{};
    } else if (arg == "cost") {
      options.error_distribution_metrics = false;
    } else if (arg == "baseline") {
      quadsmc::SetAvx2Allowed(false);
    } else {
      std::fprintf(stderr, "simulate_once: unknown argument '%s' (pd, cost, baseline)\n", arg.c_str());
      return 2;
    }
  }
  const quadsmc::SimulationResult r = quadsmc::Simulate(sc, options);
  std::printf("%s: iae_x %.17g diverged %d\n", argv[1], r.metrics.position[0].iae, r.diverged ? 1 : 0);
  return 0;
}
