// The two builds of the hot loops (quadsmc/core/cpu_dispatch.h): a run takes
// the AVX2 build where the CPU has it and the baseline x86-64 build where it
// does not, and the promise is that nobody can tell which from the results.
// Checked bit for bit on every built-in scenario under both controllers (the
// disturbed, model-step and attitude-only scenarios included), so any change
// to the AVX2 build that reorders or contracts an operation fails here.
#include "quadsmc/core/cpu_dispatch.h"

#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/scenario_io.h"

namespace quadsmc {
namespace {

// Every number a run reports, as bit patterns (NaN == NaN when the bits agree).
std::vector<std::uint64_t> Bits(const SimulationResult& r) {
  std::vector<double> v{r.diverged ? 1.0 : 0.0, r.diverged_at_s};
  const RunMetrics& m = r.metrics;
  for (const auto* axes : {&m.position, &m.attitude}) {
    for (const ErrorIndices& e : *axes) {
      v.insert(v.end(), {e.iae, e.ise, e.mae, e.rms_last_half, e.overshoot, e.settling_time_s, e.min, e.max,
                         e.share_within_band, e.std_dev});
    }
  }
  for (const InputIndices& in : m.inputs) v.insert(v.end(), {in.isci, in.max_abs, in.chattering});
  v.insert(v.end(), {m.attitude_error_rms_last_half, m.max_tilt_rad, m.motor_saturation_share, m.duration_s});
  const RigidBodyState& x = r.final_state;
  for (int i = 0; i < 3; ++i) v.insert(v.end(), {x.p_WB[i], x.v_WB_W[i], x.w_WB_B[i]});
  for (int i = 0; i < 9; ++i) v.push_back(x.R_WB(i));
  std::vector<std::uint64_t> bits;
  for (double d : v) bits.push_back(std::bit_cast<std::uint64_t>(d));
  return bits;
}

SimulationResult RunWithAvx2(const Scenario& sc, bool avx2_allowed) {
  SetAvx2Allowed(avx2_allowed);
  SimulationResult r = Simulate(sc);
  SetAvx2Allowed(true);
  return r;
}

TEST(CpuDispatch, BaselineAndAvx2BuildsGiveTheSameBitsOnEveryBuiltInScenario) {
  // GIVEN a CPU with AVX2 (elsewhere there is only one build to run)
  SetAvx2Allowed(true);
  if (!UseAvx2()) GTEST_SKIP() << "this CPU has no AVX2: only the baseline build runs";
  int runs = 0;
  for (const std::string& name : io::EmbeddedNames("scenarios")) {
    Scenario sc = io::ReadScenario(name);
    sc.state = StateSource::kTrue;
    for (int controller = 0; controller < 2; ++controller) {
      if (controller == 1) {
        const bool smc = std::holds_alternative<SmcGains>(sc.gains);
        sc.gains = smc ? ControllerGains(PdGains{}) : ControllerGains(SmcGains{});
      }
      // WHEN the same run goes through the baseline and the AVX2 build
      const SimulationResult baseline = RunWithAvx2(sc, false);
      const SimulationResult avx2 = RunWithAvx2(sc, true);
      // THEN every reported number has the same bits
      EXPECT_EQ(Bits(baseline), Bits(avx2)) << name << (controller == 1 ? " (other controller)" : "");
      ++runs;
    }
  }
  EXPECT_GE(runs, 10) << "the built-in scenarios should all have run";
}

TEST(CpuDispatch, SwitchingTheAvx2BuildOffIsObeyed) {
  SetAvx2Allowed(false);
  EXPECT_FALSE(UseAvx2());
  SetAvx2Allowed(true);
}

}  // namespace
}  // namespace quadsmc
