#include "quadsmc/core/vehicle.h"

#include <gtest/gtest.h>

#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

TEST(MotorMixer, MatchesEq5ForKnownThrusts) {
  // GIVEN l = 0.2 m, k_Q = 0.016 m and thrusts T1..T4 = 1, 2, 3, 4 N
  const MotorMixer mixer(0.2, 0.016);
  const Vec4d u = mixer.ToInputs(Vec4d(1, 2, 3, 4));
  // THEN eq. (5): u1 = sum, u2 = (T2 - T4) l, u3 = (T3 - T1) l, u4 = k_Q (T1 - T2 + T3 - T4)
  constexpr double kTol = 1e-15;  // a few roundings of O(1) numbers
  EXPECT_NEAR(u[0], 10.0, kTol);
  EXPECT_NEAR(u[1], -0.4, kTol);
  EXPECT_NEAR(u[2], 0.4, kTol);
  EXPECT_NEAR(u[3], -0.032, kTol);
}

TEST(MotorMixer, InverseIsExactOnRandomInputs) {
  estimation::Rng rng(11);
  const MotorMixer mixer(0.17, 0.013);
  for (int i = 0; i < 200; ++i) {
    Vec4d T;
    for (int k = 0; k < 4; ++k) T[k] = test::UniformIn(rng, -5.0, 20.0);
    EXPECT_LT((mixer.ToMotorThrusts(mixer.ToInputs(T)) - T).norm(), 1e-12);
    const Vec4d u = mixer.ToInputs(T);
    EXPECT_LT((mixer.ToInputs(mixer.ToMotorThrusts(u)) - u).norm(), 1e-12);
  }
}

TEST(ApplyMotorLimits, ClipsEachMotorAndReportsSaturation) {
  VehicleParams v;
  v.motor_limits_enabled = true;
  v.motor_thrust_min_N = 0.5;
  v.motor_thrust_max_N = 8.0;
  const MotorMixer mixer(v.arm_length_m, v.yaw_moment_per_thrust_m);
  // A hover command well inside the limits passes unchanged.
  const Vec4d hover(19.62, 0.0, 0.0, 0.0);
  const ActuatorOutput a = ApplyMotorLimits(mixer, v, hover);
  EXPECT_FALSE(a.saturated);
  EXPECT_LT((a.u_applied - hover).norm(), 1e-12);
  // A large roll moment needs T2 - T4 = 40 N / 0.2 m... far beyond 8 N: clipped.
  const ActuatorOutput b = ApplyMotorLimits(mixer, v, Vec4d(19.62, 8.0, 0.0, 0.0));
  EXPECT_TRUE(b.saturated);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(b.motor_thrusts_N[i], v.motor_thrust_min_N);
    EXPECT_LE(b.motor_thrusts_N[i], v.motor_thrust_max_N);
  }
  // What is applied is what the clipped motors produce.
  EXPECT_LT((b.u_applied - mixer.ToInputs(b.motor_thrusts_N)).norm(), 1e-12);
  EXPECT_LT(b.u_applied[1], 8.0);
}

TEST(ValidateVehicle, RejectsUnphysicalParameters) {
  VehicleParams v;
  v.inertia_B_kgm2 = Vec3d(0.03, 0.03, 0.05).asDiagonal();
  EXPECT_EQ(ValidateVehicle(v), "");
  VehicleParams neg = v;
  neg.mass_kg = -1.0;
  EXPECT_NE(ValidateVehicle(neg).find("mass_kg"), std::string::npos);
  VehicleParams tri = v;
  tri.inertia_B_kgm2 = Vec3d(0.01, 0.01, 0.05).asDiagonal();  // 0.01 + 0.01 < 0.05
  EXPECT_NE(ValidateVehicle(tri).find("triangle"), std::string::npos);
  VehicleParams weak = v;
  weak.motor_limits_enabled = true;
  weak.motor_thrust_max_N = 4.0;  // 4 x 4 N < 2 kg x 9.81
  EXPECT_NE(ValidateVehicle(weak).find("cannot lift"), std::string::npos);
}

}  // namespace
}  // namespace quadsmc
