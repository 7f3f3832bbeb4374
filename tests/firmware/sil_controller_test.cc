// Software-in-the-loop agreement of the C controller with the C++ cascade.
#include "quadsmc/firmware/sil_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>

#include <gtest/gtest.h>

#include "quadsmc/core/closed_loop.h"
#include "quadsmc/firmware/rounded_input_cascade.h"
#include "quadsmc/firmware/trajectory_compare.h"
#include "quadsmc/firmware/verification.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"
#include "tests/common/random_states.h"

namespace quadsmc::firmware {
namespace {

SmcController LawFor(const SmcGains& g, const NominalModel& m) { return SmcController(g, m); }
PdController LawFor(const PdGains& g, const NominalModel& m) { return PdController(g, m); }
PidController LawFor(const PidGains& g, const NominalModel& m) { return PidController(g, m); }

SimulationResult RunRounded(const Scenario& sc, const SimulationOptions& o) {
  return std::visit(
      [&](const auto& g) {
        const auto law = LawFor(g, NominalModelOf(sc.vehicle));
        const CascadeController<std::decay_t<decltype(law)>> cpp(law, CascadeSettingsOf(sc));
        return SimulateClosedLoop(sc, RoundedInputCascade(cpp), o);
      },
      sc.gains);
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
  quadsmc_controller_params p = MakeControllerParams(sc.gains, sc.vehicle, sc.rates, CascadeSettingsOf(sc));
  p.outer.eta_mps2[0] *= 1.001f;
  const SimulationResult c = SimulateClosedLoop(sc, CFlightController(p), o);
  // THEN its deviation exceeds the tolerance: the tolerance is tight enough to matter
  const SilTolerance tol;
  const TrajectoryDeviation d_c = CompareTrajectories(cpp, c);
  const TrajectoryDeviation d_round = CompareTrajectories(cpp, rounded);
  EXPECT_GT(d_c.max_position_m, std::max(tol.factor * d_round.max_position_m, tol.floor_position_m));
}

// The PD and PID laws of the C controller, on the helix with a mass and inertia step (Case 1).
class GeometricSil : public ::testing::TestWithParam<std::string> {};

TEST_P(GeometricSil, CControllerTracksTheCppTrajectoryAndCatchesAOnePerMilleSlip) {
  // GIVEN helix Case 1 flown with the built-in PD or PID gains
  Scenario sc = io::ReadScenario("helix_case1");
  sc.gains = io::ReadGainsFile(GetParam()).gains;
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  const SimulationResult cpp = SimulateWithCppController(sc, o);
  const SimulationResult rounded = RunRounded(sc, o);
  const SimulationResult c = SimulateWithCController(sc, o);
  const TrajectoryDeviation d_round = CompareTrajectories(cpp, rounded);
  const TrajectoryDeviation d_c = CompareTrajectories(cpp, c);
  const SilTolerance tol;
  const double tol_p = std::max(tol.factor * d_round.max_position_m, tol.floor_position_m);
  const double tol_R = std::max(tol.factor * d_round.max_attitude_rad, tol.floor_attitude_rad);
  std::printf("%s: rounding-only dp %.3g m dR %.3g rad | C dp %.3g m dR %.3g rad\n", GetParam().c_str(),
              d_round.max_position_m, d_round.max_attitude_rad, d_c.max_position_m, d_c.max_attitude_rad);
  // THEN the C run stays within the float32-derived tolerance (same rule as for SMC) and ran in float32
  EXPECT_FALSE(c.diverged);
  EXPECT_TRUE(d_c.same_length);
  EXPECT_LE(d_c.max_position_m, tol_p);
  EXPECT_LE(d_c.max_attitude_rad, tol_R);
  EXPECT_GT(d_c.max_attitude_rad, 0.0);
  // and a 0.1 % slip in one gain of this law is caught: kp (PD) and the integral gain ki (PID),
  // each in x only.
  quadsmc_controller_params p = MakeControllerParams(sc.gains, sc.vehicle, sc.rates, CascadeSettingsOf(sc));
  if (p.controller_kind == QUADSMC_CONTROLLER_PID) {
    p.geometric.ki_1ps3[0] *= 1.001f;
  } else {
    p.geometric.kp_1ps2[0] *= 1.001f;
  }
  const TrajectoryDeviation d_slip = CompareTrajectories(cpp, SimulateClosedLoop(sc, CFlightController(p), o));
  std::printf("%s: 0.1 %% slip dp %.3g m (tolerance %.3g m)\n", GetParam().c_str(), d_slip.max_position_m, tol_p);
  EXPECT_GT(d_slip.max_position_m, tol_p);
}

INSTANTIATE_TEST_SUITE_P(PdAndPid, GeometricSil, ::testing::Values("paper_pd", "paper_pid"));

// The thrust-vector bound of the C controller, for each law, on helix Case 1 (it starts about
// 1 m off the path, so the 35 degree cone binds for the first second).
class BoundedSil : public ::testing::TestWithParam<std::string> {};

TEST_P(BoundedSil, CControllerTracksTheBoundedCppTrajectoryAndCatchesASlipInTheCone) {
  // GIVEN helix Case 1 with the built-in gains of one law, bounded at 35 degrees and 2.5 m g
  Scenario sc = io::ReadScenario("helix_case1");
  ThrustVectorBound b;
  b.max_tilt_rad = 35.0 * M_PI / 180.0;
  b.max_thrust_N = 2.5 * sc.vehicle.mass_kg * sc.vehicle.gravity_mps2;
  sc.gains = WithThrustBound(io::ReadGainsFile(GetParam()).gains, b);
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  const SimulationResult cpp = SimulateWithCppController(sc, o);
  const SimulationResult rounded = RunRounded(sc, o);
  const SimulationResult c = SimulateWithCController(sc, o);
  const TrajectoryDeviation d_round = CompareTrajectories(cpp, rounded);
  const TrajectoryDeviation d_c = CompareTrajectories(cpp, c);
  const SilTolerance tol;
  const double tol_p = std::max(tol.factor * d_round.max_position_m, tol.floor_position_m);
  const double tol_R = std::max(tol.factor * d_round.max_attitude_rad, tol.floor_attitude_rad);
  std::printf("%s bounded: rounding-only dp %.3g m dR %.3g rad | C dp %.3g m dR %.3g rad\n", GetParam().c_str(),
              d_round.max_position_m, d_round.max_attitude_rad, d_c.max_position_m, d_c.max_attitude_rad);
  // THEN the C run stays within the float32-derived tolerance (the rule of the unbounded laws)
  EXPECT_FALSE(c.diverged);
  EXPECT_TRUE(d_c.same_length);
  EXPECT_LE(d_c.max_position_m, tol_p);
  EXPECT_LE(d_c.max_attitude_rad, tol_R);
  // and the bound is really in the C law: the unbounded C controller leaves the tolerance,
  const quadsmc_controller_params p = MakeControllerParams(sc.gains, sc.vehicle, sc.rates, CascadeSettingsOf(sc));
  quadsmc_controller_params off = p;
  off.thrust_bound.max_tilt_rad = 0.0f;
  off.thrust_bound.max_thrust_N = 0.0f;
  EXPECT_GT(CompareTrajectories(cpp, SimulateClosedLoop(sc, CFlightController(off), o)).max_position_m, tol_p);
  // and so does a cone 0.1 % wider (a porting slip in the bound).
  quadsmc_controller_params slip = p;
  slip.thrust_bound.max_tilt_rad *= 1.001f;
  const TrajectoryDeviation d_slip = CompareTrajectories(cpp, SimulateClosedLoop(sc, CFlightController(slip), o));
  std::printf("%s bounded: 0.1 %% wider cone dp %.3g m (tolerance %.3g m)\n", GetParam().c_str(), d_slip.max_position_m,
              tol_p);
  EXPECT_GT(d_slip.max_position_m, tol_p);
}

INSTANTIATE_TEST_SUITE_P(EveryLaw, BoundedSil, ::testing::Values("paper_smc", "paper_pd", "paper_pid"));

TEST(CController, PdKindIgnoresTheIntegralFieldsAndPidWithZeroIntegralGainsIsPd) {
  // GIVEN the same geometric gains as PD, and as PID with ki = kI = 0 but non-zero limits
  const Scenario sc = io::ReadScenario("helix");
  PidGains pid;
  pid.ki.setZero();
  PdGains pd{pid.kp, pid.kd, pid.kR, pid.kw, pid.thrust_bound};
  quadsmc_controller_params p_pd = MakeControllerParams(pd, sc.vehicle, sc.rates, CascadeSettingsOf(sc));
  // stray values in the fields PD must not read
  for (int i = 0; i < 3; ++i) p_pd.geometric.ki_1ps3[i] = p_pd.geometric.kI_1ps3[i] = 7.0f;
  p_pd.geometric.integral_limit_mps2[0] = 1.0f;
  const quadsmc_controller_params p_pid = MakeControllerParams(pid, sc.vehicle, sc.rates, CascadeSettingsOf(sc));
  Scenario with_pd = sc;
  with_pd.gains = pd;
  const SimulationResult a = SimulateClosedLoop(with_pd, CFlightController(p_pd), {});
  const SimulationResult b = SimulateClosedLoop(with_pd, CFlightController(p_pid), {});
  // THEN both fly the same float32 trajectory, bit for bit
  EXPECT_EQ(a.final_state.p_WB, b.final_state.p_WB);
  EXPECT_EQ(a.final_state.R_WB, b.final_state.R_WB);
}

TEST(CMixer, MatchesTheCppMixer) {
  // Seeded random commands through the C mixer and the C++ ApplyMotorLimits.
  VehicleParams v;
  v.motor_limits_enabled = true;
  v.motor_thrust_min_N = 0.5;
  v.motor_thrust_max_N = 9.0;
  const quadsmc_controller_params p = MakeControllerParams(SmcGains{}, v, LoopRates{}, CascadeSettings{});
  const MotorMixer mixer(v.arm_length_m, v.yaw_moment_per_thrust_m);
  estimation::Rng rng(6);
  for (int k = 0; k < 500; ++k) {
    Vec4d u;
    u[0] = test::UniformIn(rng, 0.0, 40.0);
    u[1] = test::UniformIn(rng, -1.0, 1.0);
    u[2] = test::UniformIn(rng, -1.0, 1.0);
    u[3] = 0.05 * test::UniformIn(rng, -1.0, 1.0);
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
