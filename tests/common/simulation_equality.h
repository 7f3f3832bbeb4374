// Bit-for-bit equality of two simulation results (metrics, log, final state),
// for tests that claim a change leaves a simulation exactly unchanged.
#pragma once

#include <cstring>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"

namespace quadsmc::testing_util {

// RunMetrics is doubles only (no padding), so memcmp compares every index
// bitwise, NaNs (an axis that never settled) included.
static_assert(std::is_standard_layout_v<RunMetrics> && sizeof(RunMetrics) % sizeof(double) == 0);

inline void ExpectBitIdentical(const SimulationResult& a, const SimulationResult& b, const std::string& what) {
  EXPECT_EQ(a.diverged, b.diverged) << what;
  EXPECT_EQ(a.diverged_at_s, b.diverged_at_s) << what;
  EXPECT_EQ(a.divergence_reason, b.divergence_reason) << what;
  EXPECT_EQ(a.planned_duration_s, b.planned_duration_s) << what;
  EXPECT_EQ(std::memcmp(&a.metrics, &b.metrics, sizeof(RunMetrics)), 0) << what << ": metrics differ";
  EXPECT_TRUE(a.final_state.p_WB == b.final_state.p_WB && a.final_state.v_WB_W == b.final_state.v_WB_W &&
              a.final_state.R_WB == b.final_state.R_WB && a.final_state.w_WB_B == b.final_state.w_WB_B)
      << what << ": final state differs";
  ASSERT_EQ(a.log.size(), b.log.size()) << what;
  for (std::size_t i = 0; i < a.log.size(); ++i) {
    const LogRow& x = a.log[i];
    const LogRow& y = b.log[i];
    const bool same = x.t_s == y.t_s && x.p_WB == y.p_WB && x.p_WD == y.p_WD && x.v_WB_W == y.v_WB_W &&
                      x.e_p_W == y.e_p_W && x.e_R_B == y.e_R_B && x.e_w_B == y.e_w_B &&
                      x.smc_s_outer_mps == y.smc_s_outer_mps && x.smc_s_inner_radps == y.smc_s_inner_radps &&
                      x.q_WB == y.q_WB && x.u == y.u && x.motor_thrusts_N == y.motor_thrusts_N &&
                      x.motor_commands_N == y.motor_commands_N && x.tilt_rad == y.tilt_rad &&
                      x.saturated == y.saturated;
    if (!same) {
      ADD_FAILURE() << what << ": log row " << i << " (t = " << x.t_s << ") differs";
      return;
    }
  }
}

}  // namespace quadsmc::testing_util
