#include "quadsmc/core/actuator_dynamics.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"
#include "tests/common/hover_step.h"
#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

using test::PaperVehicle;

constexpr double kMotorTestDt_s = 1e-3;

VehicleParams SmallVehicle() {
  VehicleParams v = PaperVehicle();
  v.inertia_B_kgm2 = Vec3d(0.035, 0.035, 0.06).asDiagonal();
  return v;
}

TEST(ActuatorDynamics, IdealVehicleHasNone) {
  VehicleParams v = PaperVehicle();
  EXPECT_FALSE(HasActuatorDynamics(v));
  v.computation_delay_periods = 1;
  EXPECT_TRUE(HasActuatorDynamics(v));
  v = PaperVehicle();
  v.motor_dynamics.time_constant_s = 0.02;
  EXPECT_TRUE(HasActuatorDynamics(v));
}

TEST(ActuatorDynamics, ThrustLagFollowsTheExactZeroOrderHoldSolutionForAnyTimeConstant) {
  // GIVEN time constants from far below the period (where RK4 on the ODE is unstable) to far above it
  for (const double tau : {1e-5, 3e-4, 1e-3, 0.025, 1.0}) {
    VehicleParams v = SmallVehicle();
    v.motor_dynamics.time_constant_s = tau;
    const ActuatorModel model(v, kMotorTestDt_s);
    const MotorMixer mixer(v.arm_length_m, v.yaw_moment_per_thrust_m);
    ActuatorMemory mem;
    const Vec4d T0(4.0, 5.0, 6.0, 7.0), T1(8.0, 2.0, 5.0, 3.0);
    // WHEN the motors settle on T0 (the first command) and are then held at T1 for n periods
    const ActuatorOutput first = model.Step(mixer.ToInputs(T0), &mem);
    // The mixer's round trip is exact to a few ulps of the thrusts.
    EXPECT_LT((first.motor_thrusts_N - T0).norm(), 1e-13) << tau;
    for (int n = 1; n <= 50; ++n) {
      const ActuatorOutput out = model.Step(mixer.ToInputs(T1), &mem);
      // THEN every period starts at T1 + (T0 - T1) exp(-(n-1) dt / tau) ...
      const Vec4d expected = T1 + (T0 - T1) * std::exp(-(n - 1) * kMotorTestDt_s / tau);
      // 1e-12 N: a few ulps of 8 N accumulated over 50 multiplications by exp(-dt/tau).
      EXPECT_LT((out.motor_thrusts_N - expected).norm(), 1e-12) << "tau " << tau << " n " << n;
      // ... and inside the period the thrust is the same closed form at s.
      const Vec4d mid = T1 + (T0 - T1) * std::exp(-((n - 1) * kMotorTestDt_s + 0.5 * kMotorTestDt_s) / tau);
      EXPECT_LT((model.ThrustsAt(mem, 0.5 * kMotorTestDt_s) - mid).norm(), 1e-12) << "tau " << tau << " n " << n;
      // Convex combination of T0 and T1: never outside their range (no RK overshoot).
      for (int i = 0; i < 4; ++i) {
        EXPECT_GE(out.motor_thrusts_N[i], std::min(T0[i], T1[i]) - 1e-12);
        EXPECT_LE(out.motor_thrusts_N[i], std::max(T0[i], T1[i]) + 1e-12);
      }
    }
  }
}

TEST(ActuatorDynamics, ComputationDelayAppliesTheCommandOfExactlyDPeriodsBefore) {
  for (const int d : {1, 2, 5}) {
    VehicleParams v = SmallVehicle();
    v.computation_delay_periods = d;
    const ActuatorModel model(v, kMotorTestDt_s);
    ActuatorMemory mem;
    for (int k = 0; k < 20; ++k) {
      const Vec4d u(20.0 + k, 0.01 * k, -0.02 * k, 0.001 * k);
      const ActuatorOutput out = model.Step(u, &mem);
      // Before d commands exist the first one acts (as if flown before t = 0).
      const int due = std::max(0, k - d);
      EXPECT_EQ(out.u_applied, Vec4d(20.0 + due, 0.01 * due, -0.02 * due, 0.001 * due)) << "d " << d << " k " << k;
    }
  }
}

TEST(ActuatorDynamics, RotorSpeedModelSettlesOnTheCommandedThrustAndClipsAtTheSpeedLimit) {
  VehicleParams v = SmallVehicle();
  v.motor_dynamics.time_constant_s = 0.025;
  v.motor_dynamics.thrust_coefficient_N_per_radps2 = 8.54858e-6;
  v.motor_dynamics.max_speed_radps = 1000.0;  // 8.55 N per motor
  const ActuatorModel model(v, kMotorTestDt_s);
  const MotorMixer mixer(v.arm_length_m, v.yaw_moment_per_thrust_m);
  ActuatorMemory mem;
  const Vec4d T_hover = Vec4d::Constant(v.mass_kg * v.gravity_mps2 / 4.0);
  ActuatorOutput out = model.Step(mixer.ToInputs(T_hover), &mem);
  // T = k_f (sqrt(T / k_f))^2: equal to a few ulps.
  EXPECT_LT((out.motor_thrusts_N - T_hover).norm(), 1e-12);
  EXPECT_FALSE(out.saturated);
  // A command above the ceiling: after 20 tau the thrust is k_f w_max^2 (exp(-20) ~ 2e-9 of the gap).
  const Vec4d T_big = Vec4d::Constant(12.0);
  for (int k = 0; k < 500; ++k) out = model.Step(mixer.ToInputs(T_big), &mem);
  EXPECT_TRUE(out.saturated);
  EXPECT_NEAR(out.motor_thrusts_N[0], 8.54858e-6 * 1e6, 1e-6);
}

Scenario HoverStep(const VehicleParams& v) {
  SmcGains g;
  g.outer.c = g.outer.k = Vec3d::Constant(2.0);
  g.outer.eta = Vec3d::Constant(1.0);
  g.outer.phi = Vec3d::Constant(0.5);
  g.inner.beta = g.inner.lambda = Vec3d::Constant(20.0);
  return test::HoverStepScenario(v, g, 3.0);
}

TEST(ActuatorDynamics, AVanishingTimeConstantConvergesToTheIdealLoop) {
  const SimulationResult ideal = Simulate(HoverStep(SmallVehicle()));
  double previous = std::numeric_limits<double>::infinity();
  for (const double tau : {1e-3, 1e-4, 1e-5}) {
    VehicleParams v = SmallVehicle();
    v.motor_dynamics.time_constant_s = tau;
    const SimulationResult lagged = Simulate(HoverStep(v));
    ASSERT_FALSE(lagged.diverged);
    const double gap = (lagged.final_state.p_WB - ideal.final_state.p_WB).norm();
    // A first-order lag of tau acts like a delay of tau: the final-state gap shrinks with tau
    // (at least 5x per decade; linear would be 10x).
    EXPECT_LT(gap, previous / 5.0) << tau;
    previous = gap;
  }
  // 1e-6 m at tau = 10 us: the step moves 0.2 m in about 2 s, so a 10 us shift is ~1e-6 m.
  EXPECT_LT(previous, 1e-6);
}

TEST(ActuatorDynamics, HoverIsAnExactEquilibriumWithLagAndDelay) {
  VehicleParams v = SmallVehicle();
  v.motor_dynamics.time_constant_s = 0.025;
  v.motor_dynamics.thrust_coefficient_N_per_radps2 = 8.54858e-6;
  v.computation_delay_periods = 2;
  Scenario s = HoverStep(v);
  HoverStepTrajectory h;
  h.p0_W = h.p1_W = Vec3d(0, 0, 1);
  s.trajectory = Trajectory(h);
  const SimulationResult r = Simulate(s);
  ASSERT_FALSE(r.diverged);
  // The motors start at the steady state of the first (hover) command: no transient.
  // 1e-9 m: rounding of m g through the mixer and sqrt/square over 3000 steps.
  EXPECT_LT((r.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-9);
}

}  // namespace
}  // namespace quadsmc
