// One batch of N helix lanes (or the minimal baseline), for callgrind counts:
//   valgrind --tool=callgrind --toggle-collect='quadsmc::SimulateBatch*' build/bench/batch_once 64
//   valgrind --tool=callgrind --toggle-collect='quadsmc::bench::MinimalLeePdHelix*' build/bench/batch_once baseline
// An optional second argument F flies lanes F .. F+N-1 of batch_bench's set (lane i has its outer
// reaching gain scaled by 1 + i/1000), e.g. `batch_once 64 960` for the last 64 lanes of a batch of 1024.
// Divide callgrind's "Collected" count by N for the per-lane figure.
// `batch_once dump` prints every metric of every built-in true-state scenario under its own law, SMC+SMC,
// PD+PD and the PID (with and without its attitude integral), all batched, to 17 digits, to compare two
// builds of the batch (bench/compare_dump.py BEFORE AFTER; identical files mean bit-identical results).
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "bench/minimal_baseline.h"
#include "quadsmc/core/batch/batch_simulator.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/scenario_io.h"

namespace {

void Dump(const std::string& name, const quadsmc::SimulationResult& r) {
  const quadsmc::RunMetrics& m = r.metrics;
  std::printf("%s diverged %d at %.17g %s\n", name.c_str(), r.diverged ? 1 : 0, r.diverged_at_s,
              r.divergence_reason.c_str());
  for (int i = 0; i < 3; ++i) {
    for (const auto* e : {&m.position[i], &m.attitude[i]}) {
      std::printf("%s %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", name.c_str(), e->iae, e->ise,
                  e->mae, e->rms_last_half, e->overshoot, e->settling_time_s, e->min, e->max, e->share_within_band,
                  e->std_dev);
    }
  }
  for (const auto& in : m.inputs)
    std::printf("%s %.17g %.17g %.17g\n", name.c_str(), in.isci, in.max_abs, in.chattering);
  std::printf("%s %.17g %.17g %.17g %.17g\n", name.c_str(), m.attitude_error_rms_last_half, m.max_tilt_rad,
              m.motor_saturation_share, m.duration_s);
  const auto& x = r.final_state;
  for (int i = 0; i < 3; ++i) {
    std::printf("%s %.17g %.17g %.17g %.17g %.17g %.17g\n", name.c_str(), x.p_WB[i], x.v_WB_W[i], x.w_WB_B[i],
                x.R_WB(i, 0), x.R_WB(i, 1), x.R_WB(i, 2));
  }
}

// Every built-in scenario on true state under each law, batched by (duration, rates); those the batch
// does not take are listed as skipped.
int DumpBuiltIns() {
  using quadsmc::Scenario;
  std::map<std::tuple<double, double, double, int>, std::vector<Scenario>> groups;
  for (const std::string& name : quadsmc::io::EmbeddedNames("scenarios")) {
    Scenario sc = quadsmc::io::ReadScenario(name);
    sc.state = quadsmc::StateSource::kTrue;
    quadsmc::PidGains pid_i;
    pid_i.kI_R = quadsmc::Vec3d::Constant(4.0);
    const std::vector<std::pair<std::string, quadsmc::ControllerGains>> laws = {{"", sc.gains},
                                                                                {"/smc", quadsmc::SmcGains{}},
                                                                                {"/pd", quadsmc::PdGains{}},
                                                                                {"/pid", quadsmc::PidGains{}},
                                                                                {"/pid_i", pid_i}};
    for (const auto& [suffix, gains] : laws) {
      Scenario v = sc;
      v.gains = gains;
      v.name = name + suffix;
      if (const std::string why = quadsmc::BatchUnsupportedReason(v); !why.empty()) {
        std::printf("%s skipped: %s\n", v.name.c_str(), why.c_str());
        continue;
      }
      groups[{v.duration_s, v.rates.inner_hz, v.rates.outer_hz, v.rates.substeps}].push_back(v);
    }
  }
  for (const auto& [key, scenarios] : groups) {
    const std::vector<quadsmc::SimulationResult> r = quadsmc::SimulateBatch(scenarios);
    for (std::size_t i = 0; i < r.size(); ++i) Dump(scenarios[i].name, r[i]);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: batch_once N [FIRST] | baseline | dump\n");
    return 2;
  }
  if (std::string(argv[1]) == "dump") return DumpBuiltIns();
  if (std::string(argv[1]) == "baseline") {
    std::printf("baseline x %.17g\n", quadsmc::bench::MinimalLeePdHelix(20.0));
    return 0;
  }
  const long n = std::strtol(argv[1], nullptr, 10);
  const long first = argc > 2 ? std::strtol(argv[2], nullptr, 10) : 0;
  if (n < 1 || first < 0) return 2;
  const quadsmc::Scenario helix = quadsmc::io::ReadScenario("helix");
  std::vector<quadsmc::Scenario> lanes(static_cast<std::size_t>(n), helix);
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    std::get<quadsmc::SmcGains>(lanes[i].gains).outer.k *= 1.0 + 1e-3 * double(i + static_cast<std::size_t>(first));
  }
  const std::vector<quadsmc::SimulationResult> r = quadsmc::SimulateBatch(lanes);
  std::printf("%s x%zu: lane 0 iae_x %.17g\n", quadsmc::BatchTargetName().c_str(), quadsmc::BatchLaneWidth(),
              r[0].metrics.position[0].iae);
  return 0;
}
