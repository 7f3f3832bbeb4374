// Software-in-the-loop agreement of the C controller with the C++ cascade.
#include "quadsmc/firmware/sil_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/core/closed_loop.h"
#include "quadsmc/firmware/rounded_input_cascade.h"
#include "quadsmc/firmware/trajectory_compare.h"
#include "quadsmc/firmware/verification.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"

namespace quadsmc::firmware {
namespace {

SimulationResult RunRounded(const Scenario& sc, const SimulationOptions& o) {
  const CascadeController<SmcController> cpp(SmcController(std::get<SmcGains>(sc.gains), NominalModelOf(sc.vehicle)),
                                             CascadeSettingsOf(sc));
  return SimulateClosedLoop(sc, RoundedInputCascade(cpp), o);
}

class SilAgreement : public ::testing::TestWithParam<std::string> {};

TEST_P(SilAgreement, CControllerTracksTheCppTrajectory) {
  // GIVEN a validation scenario with the paper's SMC gains
  const Scenario sc = io::ReadScenario(GetParam());
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  // WHEN the C++ cascade, the C++ cascade on float32-rounded inputs, and the C controller fly it
  const SimulationResult cpp = SimulateWithCppController(sc, o);
  const SimulationResult rounded = RunRounded(sc, o);
  const SimulationResult c = SimulateWithCController(sc, o);
  const TrajectoryDeviation d_round = CompareTrajectories(cpp, rounded);
  const TrajectoryDeviation d_c = CompareTrajectories(cpp, c);
  std::printf("%s: rounding-only dp %.3g m dR %.3g rad | C dp %.3g m dR %.3g rad | C IAE_x %.6f vs %.6f\n",
              GetParam().c_str(), d_round.max_position_m, d_round.max_attitude_rad, d_c.max_position_m,
              d_c.max_attitude_rad, c.metrics.position[0].iae, cpp.metrics.position[0].iae);
  // THEN the C run stays within the float32-derived tolerance of docs/export.md:
  // 100 x what input rounding alone causes (a float32 law re-rounds ~300
  // intermediate results per step, ~sqrt(300) = 17 input-roundings' worth),
  // floors 1e-6 m / 1e-5 rad; and the metrics agree to 1e-4 relative.
  const SilTolerance tol;
  EXPECT_FALSE(c.diverged);
  EXPECT_TRUE(d_c.same_length);
  EXPECT_LE(d_c.max_position_m, std::max(tol.factor * d_round.max_position_m, tol.floor_position_m));
  EXPECT_LE(d_c.max_attitude_rad, std::max(tol.factor * d_round.max_attitude_rad, tol.floor_attitude_rad));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.metrics.position[i].iae, cpp.metrics.position[i].iae, 1e-4 * cpp.metrics.position[i].iae + 1e-9);
  }
  // and the deviation is not zero: the C code really ran in float32
  EXPECT_GT(d_c.max_attitude_rad, 0.0);
}

TEST(SilAgreement, APortingErrorOfOnePerMilleIsCaught) {
  // GIVEN the C controller with eta off by 0.1 % in x (a stand-in for a porting slip)
  const Scenario sc = io::ReadScenario("helix");
  SimulationOptions o;
  o.record_log = true;
  const SimulationResult cpp = SimulateWithCppController(sc, o);
  const SimulationResult rounded = RunRounded(sc, o);
  quadsmc_controller_params p =
      MakeControllerParams(std::get<SmcGains>(sc.gains), sc.vehicle, sc.rates, CascadeSettingsOf(sc));
  p.outer.eta_mps2[0] *= 1.001f;
  const SimulationResult c = SimulateClosedLoop(sc, CFlightController(p), o);
  // THEN its deviation exceeds the tolerance: the tolerance is tight enough to matter
  const SilTolerance tol;
  const TrajectoryDeviation d_c = CompareTrajectories(cpp, c);
  const TrajectoryDeviation d_round = CompareTrajectories(cpp, rounded);
  EXPECT_GT(d_c.max_position_m, std::max(tol.factor * d_round.max_position_m, tol.floor_position_m));
}

TEST(CMixer, MatchesTheCppMixer) {
  // Seeded random commands through the C mixer and the C++ ApplyMotorLimits.
  VehicleParams v;
  v.motor_limits_enabled = true;
  v.motor_thrust_min_N = 0.5;
  v.motor_thrust_max_N = 9.0;
  const quadsmc_controller_params p = MakeControllerParams(SmcGains{}, v, LoopRates{}, CascadeSettings{});
  const MotorMixer mixer(v.arm_length_m, v.yaw_moment_per_thrust_m);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> T(0.0, 40.0), M(-1.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const Vec4d u(T(rng), M(rng), M(rng), 0.05 * M(rng));
    float uf[4] = {float(u[0]), float(u[1]), float(u[2]), float(u[3])};
    float motors[4];
    quadsmc_mix_to_motors(&p.vehicle, uf, motors);
    for (int i = 0; i < 4; ++i) {
      const double unclipped = mixer.ToMotorThrusts(u)[i];
      // float32 inputs and ~6 operations: 1e-5 relative of the largest term (|u3|/k_Q ~ 3 N, u1 ~ 40 N)
      EXPECT_NEAR(motors[i], unclipped, 1e-5 * (u[0] + std::abs(u[3]) / v.yaw_moment_per_thrust_m + 10.0));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Validation, SilAgreement,
                         ::testing::Values("helix", "circle", "rectangle", "helix_case1", "helix_case2"));

}  // namespace
}  // namespace quadsmc::firmware
