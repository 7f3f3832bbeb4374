#include "quadsmc/core/estimation/complementary_filter.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kDt = 1e-3;

// Angle between the estimated and true "up" seen in B, R^T e3 (the third
// rows): the part of the attitude the accelerometer observes [rad].
double TiltError(const Mat3d& R_hat, const Mat3d& R) {
  return std::acos(std::clamp(R_hat.row(2).dot(R.row(2)), -1.0, 1.0));
}

struct CfRun {
  Mat3d R_true;
  ComplementaryFilterState state;
};

// Static vehicle at R_true, default MPU6000 noise, given gyro bias.
void Simulate(const ComplementaryFilter& cf, double seconds, const Vec3d& b_g, std::uint64_t seed, bool use_mag,
              CfRun* run) {
  ImuSpec spec;
  spec.gyro.bias_random_walk = spec.accel.bias_random_walk = 0.0;
  const ImuModel imu(spec);
  ImuModelState st = imu.InitialState(seed, b_g, Vec3d::Zero());
  TrueKinematics x;
  x.R_WB = run->R_true;
  const Vec3d m_B = run->R_true.transpose() * cf.params().m_W;
  const int steps = static_cast<int>(seconds / kDt);
  for (int k = 0; k < steps; ++k) {
    const ImuSample s = imu.Sample(x, k * kDt, &st);
    cf.Update(&run->state, s, kDt, use_mag ? &m_B : nullptr);
  }
}

TEST(ComplementaryFilter, TiltConvergesFromWrongAttitudesIncludingNearInverted) {
  // GIVEN initial tilt errors from 10 to 170 deg about 8 horizontal axes, and
  // true attitudes with arbitrary yaw
  const ComplementaryFilter cf;
  int case_id = 0;
  for (double angle_deg : {10.0, 45.0, 90.0, 135.0, 170.0}) {
    for (int a = 0; a < 8; ++a) {
      const double az = a * M_PI / 4.0;
      CfRun run;
      run.R_true = RotZ(0.3 * a) * RotX(0.1);
      const Vec3d axis(std::cos(az), std::sin(az), 0.0);
      run.state.q_WB = Eigen::Quaterniond(ExpSO3(Vec3d(angle_deg * kDeg * axis)) * run.R_true);
      // WHEN filtering 120 s of a static IMU. k_P = 1 rad/s gives a 1 s
      // time constant for small errors, but during the transient the
      // integrator winds up a spurious bias of about k_I theta0 / k_P
      // (0.04 rad/s from 45 deg) that decays with the slow pole k_I / k_P =
      // 0.05 1/s: 120 s leave e^-6 of it, ~1e-4 rad.
      Simulate(cf, 120.0, Vec3d::Zero(), 100 + case_id++, false, &run);
      // THEN the tilt error is below 0.5 deg. The steady error is the
      // accelerometer noise filtered by the 1 rad/s loop: 12.6 mg per sample
      // at 1 kHz -> ~0.3 mrad; 0.5 deg leaves room for the gyro noise.
      EXPECT_LT(TiltError(run.state.R_WB(), run.R_true), 0.5 * kDeg) << angle_deg << " deg, axis " << a;
      EXPECT_NEAR(run.state.q_WB.norm(), 1.0, 1e-12);
    }
  }
}

TEST(ComplementaryFilter, MagnetometerResolvesYaw) {
  // GIVEN a magnetometer with a field inclined 60 deg (m_W has an up component)
  ComplementaryFilterParams p;
  p.k_mag = 1.0;
  p.m_W = Vec3d(0.5, 0.0, -0.866);
  const ComplementaryFilter cf(p);
  Rng rng(41);
  for (int trial = 0; trial < 20; ++trial) {
    CfRun run;
    run.R_true = testing::RandomRotation(&rng, M_PI);
    run.state.q_WB = Eigen::Quaterniond(testing::RandomRotation(&rng, 150.0 * kDeg) * run.R_true);
    Simulate(cf, 120.0, Vec3d::Zero(), 200 + trial, true, &run);
    // THEN the full attitude converges (0.5 deg, as above; same slow pole)
    EXPECT_LT(RotationAngle(run.state.R_WB().transpose() * run.R_true), 0.5 * kDeg) << trial;
  }
}

TEST(ComplementaryFilter, IntegralTermRejectsGyroBias) {
  // GIVEN a gyro bias of (0.02, -0.015, 0.01) rad/s (about 1 deg/s)
  const Vec3d b_g(0.02, -0.015, 0.01);
  {
    // WITH accelerometer and magnetometer: every axis is observed, and the
    // PI loop (slow pole k_I / k_P = 0.05 1/s) recovers the bias in 150 s
    // (e^-7.5 of the initial error) to the noise floor.
    ComplementaryFilterParams p;
    p.k_mag = 1.0;
    p.m_W = Vec3d(0.5, 0.0, -0.866);
    const ComplementaryFilter cf(p);
    CfRun run;
    run.R_true = RotZ(0.7) * RotY(0.2);
    run.state.q_WB = Eigen::Quaterniond(run.R_true);
    Simulate(cf, 150.0, b_g, 300, true, &run);
    // 1e-3 rad/s: 5% of the smallest bias axis, ~e^-7.5 * 0.02 + noise.
    EXPECT_LT((run.state.b_g - b_g).cwiseAbs().maxCoeff(), 1e-3) << run.state.b_g.transpose();
    EXPECT_LT(RotationAngle(run.state.R_WB().transpose() * run.R_true), 0.2 * kDeg);
  }
  {
    // WITH the accelerometer alone, level: the bias about the vertical is
    // unobservable, the horizontal ones are estimated, and the tilt is right.
    const ComplementaryFilter cf;
    CfRun run;
    run.R_true = Mat3d::Identity();
    Simulate(cf, 150.0, b_g, 301, false, &run);
    EXPECT_LT((run.state.b_g - b_g).head<2>().cwiseAbs().maxCoeff(), 1e-3);
    EXPECT_LT(TiltError(run.state.R_WB(), run.R_true), 0.2 * kDeg);
  }
  {
    // WITHOUT the integral term the tilt settles off by about |b_xy| / k_P =
    // 0.025 rad = 1.4 deg: the I term is what rejects the bias.
    ComplementaryFilterParams p;
    p.k_i = 0.0;
    const ComplementaryFilter cf(p);
    CfRun run;
    run.R_true = Mat3d::Identity();
    Simulate(cf, 30.0, b_g, 302, false, &run);
    EXPECT_NEAR(TiltError(run.state.R_WB(), run.R_true), b_g.head<2>().norm() / p.k_p, 0.1 * kDeg);
  }
}

TEST(ComplementaryFilter, AccelerometerGateIgnoresManoeuvres) {
  // GIVEN an estimate that is right, WHEN the vehicle accelerates at 0.7 g
  // sideways (|a_m| = 1.22 g, outside the 20% gate), THEN the gyro-only
  // propagation keeps the attitude instead of tilting towards the false "up".
  const ComplementaryFilter cf;
  ComplementaryFilterState s;
  ImuSample imu;
  imu.accel_B = Vec3d(0.7 * 9.81, 0.0, 9.81);
  for (int k = 0; k < 2000; ++k) cf.Update(&s, imu, kDt);
  EXPECT_LT(RotationAngle(s.R_WB()), 1e-12);
  // AND inside the gate (0.1 g) it does react (weight 1 - 0.005/0.2 ~ 0.97).
  imu.accel_B = Vec3d(0.1 * 9.81, 0.0, 9.81);
  ComplementaryFilterState s2;
  for (int k = 0; k < 2000; ++k) cf.Update(&s2, imu, kDt);
  EXPECT_GT(RotationAngle(s2.R_WB()), 1.0 * kDeg);
}

TEST(ComplementaryFilter, TiltFromAccelInvertsTheMeasurementModel) {
  Rng rng(42);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3d R = RotY(1.2 * (rng.Uniform() - 0.5)) * RotX(1.2 * (rng.Uniform() - 0.5));
    const Vec3d a_B = R.transpose() * Vec3d(0, 0, 9.81);
    const Mat3d R_hat = ComplementaryFilter::TiltFromAccel(a_B).toRotationMatrix();
    // Compare the vectors (acos near 1 resolves only sqrt(eps) ~ 1.5e-8 rad).
    EXPECT_LT((R_hat.row(2) - R.row(2)).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace quadsmc::estimation
