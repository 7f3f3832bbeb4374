// Cost of one step of the exported C controller (quadsmc/firmware/c/quadsmc_control.c)
// on the build machine. The Cortex-M4 instruction estimate is in docs/export.md.
#include <benchmark/benchmark.h>

#include "quadsmc/firmware/sil_controller.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"

namespace {

using namespace quadsmc;

struct Fixture {
  quadsmc_controller_params p{};
  quadsmc_controller_state s{};
  quadsmc_state x{};
  quadsmc_reference r{};
  Fixture() {
    const Scenario sc = io::ReadScenario("helix");
    p = firmware::MakeControllerParams(std::get<SmcGains>(sc.gains), sc.vehicle, sc.rates, CascadeSettingsOf(sc));
    quadsmc_controller_init(&s);
    // a tilted, moving state off the reference, so no branch is trivial
    const Mat3d R = RotZ(0.3) * RotY(0.1) * RotX(-0.05);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) x.R_WB[i][j] = static_cast<float>(R(i, j));
    }
    x.p_WB_W_m[0] = 0.9f; x.p_WB_W_m[2] = 1.1f;
    x.v_WB_W_mps[1] = 0.8f; x.w_WB_B_radps[0] = 0.2f; x.w_WB_B_radps[2] = 3.0f;
    const FlatReference f = sc.trajectory.Evaluate(1.0);
    for (int i = 0; i < 3; ++i) {
      r.p_W_m[i] = static_cast<float>(f.p_WD[i]);
      r.v_W_mps[i] = static_cast<float>(f.v_WD_W[i]);
      r.a_W_mps2[i] = static_cast<float>(f.a_WD_W[i]);
      r.j_W_mps3[i] = static_cast<float>(f.j_WD_W[i]);
      r.s_W_mps4[i] = static_cast<float>(f.s_WD_W[i]);
    }
    r.yaw_rad = static_cast<float>(f.yaw_rad);
    r.yaw_rate_radps = static_cast<float>(f.yaw_rate_radps);
    quadsmc_outer_step(&p, &s, &x, &r);
  }
};

void BM_CInnerStep(benchmark::State& st) {
  Fixture f;
  quadsmc_inner_output out{};
  for (auto _ : st) {
    f.s.inner_steps_since_outer = 5;  // mid-period: R_WD propagation active
    quadsmc_inner_step(&f.p, &f.s, &f.x, &out);
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_CInnerStep);

void BM_COuterStep(benchmark::State& st) {
  Fixture f;
  for (auto _ : st) {
    quadsmc_outer_step(&f.p, &f.s, &f.x, &f.r);
    benchmark::DoNotOptimize(f.s);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_COuterStep);

}  // namespace

BENCHMARK_MAIN();
