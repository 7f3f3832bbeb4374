#include "quadsmc/core/desired_attitude.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

Vec3d RandomThrustDirection(estimation::Rng& rng) {
  // Thrust vectors within 80 degrees of vertical, the domain of a flying quadrotor.
  Vec3d a;
  do {
    a = test::UniformVec3(rng, -1.0, 1.0) + Vec3d(0.0, 0.0, 1.2);
  } while (a.normalized().z() < std::cos(80.0 * M_PI / 180.0));
  return 9.81 * a;
}

// The rotation the printed eq. (13) builds (cross product the other way round); kept here,
// not in the library, because its only use is to show that the printed form is wrong.
Mat3d DesiredRotationAsPrinted(const Vec3d& thrust_vector_W, double yaw_rad) {
  const Vec3d z = thrust_vector_W.normalized();
  const Vec3d xf(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Vec3d b = xf.cross(z).normalized();
  Mat3d R;
  R.col(0) = b.cross(z);
  R.col(1) = b;
  R.col(2) = z;
  return R;
}

TEST(DesiredRotation, LevelThrustAndZeroYawGiveIdentity) {
  EXPECT_LT((DesiredRotation(Vec3d(0, 0, 9.81), 0.0, Vec3d::UnitZ()) - Mat3d::Identity()).norm(), 1e-15);
}

TEST(DesiredRotation, PrintedEq13IsOffByPiInYaw_ErratumE1) {
  // The printed cross-product order gives Rz(pi) at z_b = e3, psi = 0 ...
  EXPECT_LT((DesiredRotationAsPrinted(Vec3d(0, 0, 1), 0.0) - RotZ(M_PI)).norm(), 1e-15);
  // ... and the correct matrix times Rz(pi) for any input.
  estimation::Rng rng(21);
  for (int i = 0; i < 200; ++i) {
    const Vec3d A = RandomThrustDirection(rng);
    const double psi = test::UniformIn(rng, -M_PI, M_PI);
    const Mat3d R = DesiredRotation(A, psi, Vec3d::UnitZ());
    EXPECT_LT((DesiredRotationAsPrinted(A, psi) - R * RotZ(M_PI)).norm(), 1e-12);
  }
}

TEST(DesiredRotation, IsARotationWithTheCommandedAxisAndHeading) {
  estimation::Rng rng(22);
  for (int i = 0; i < 500; ++i) {
    const Vec3d A = RandomThrustDirection(rng);
    const double psi = test::UniformIn(rng, -M_PI, M_PI);
    const Mat3d R = DesiredRotation(A, psi, Vec3d::UnitZ());
    EXPECT_TRUE(IsRotation(R, 1e-12));
    EXPECT_LT((R.col(2) - A.normalized()).norm(), 1e-14);
    // y_D is horizontal-perpendicular to x_f, so x_D lies in the vertical plane of heading psi.
    const Vec3d xf(std::cos(psi), std::sin(psi), 0.0);
    EXPECT_NEAR(R.col(1).dot(xf), 0.0, 1e-14);
    EXPECT_GT(R.col(0).dot(xf), 0.0);
  }
}

TEST(DesiredRotation, HandlesThrustAlongTheHeading) {
  // z_D parallel to x_f: the printed construction divides by zero; ours takes the heading from y_f.
  const Mat3d R = DesiredRotation(Vec3d(1, 0, 0), 0.0, Vec3d::UnitZ());
  EXPECT_TRUE(IsRotation(R, 1e-12));
  EXPECT_LT((R.col(2) - Vec3d::UnitX()).norm(), 1e-15);
  // No thrust direction at all: the fallback axis is used.
  const Mat3d F = DesiredRotation(Vec3d::Zero(), 0.3, RotX(0.2).col(2));
  EXPECT_LT((F.col(2) - RotX(0.2).col(2)).norm(), 1e-15);
}

// Central differences of R_WD(t) from the feedforward construction.
struct FiniteDifferenceRates {
  Vec3d w, dw;
};
FiniteDifferenceRates DifferentiateNumerically(const Trajectory& traj, double t, double g, const Vec3d& k) {
  const double h = 1e-4;
  const auto R = [&](double s) { return FeedforwardAttitude(traj.Evaluate(s), g, k).R_WD; };
  const auto w_at = [&](double s) {
    return Vec3d(LogSO3(R(s - h).transpose() * R(s + h)) / (2.0 * h));
  };
  return {w_at(t), (w_at(t + h) - w_at(t - h)) / (2.0 * h)};
}

TEST(FeedforwardAttitude, RatesMatchFiniteDifferencesOnSmoothReferences) {
  WaypointTrajectory wp;
  wp.t_s = {0.0, 2.0, 4.5};
  wp.p_WD = {Vec3d(0, 0, 1), Vec3d(2, 1, 2), Vec3d(0, 3, 1)};
  wp.yaw_rad = {0.0, 1.0, -0.5};
  wp.minimum_snap = true;
  const Trajectory trajs[] = {PaperHelix(), PaperVerticalCircle(), Trajectory(wp)};
  const Vec3d k = Vec3d::Constant(0.006);
  for (const Trajectory& traj : trajs) {
    for (double t : {0.3, 1.1, 2.7, 3.9}) {
      const AttitudeReference a = FeedforwardAttitude(traj.Evaluate(t), 9.81, k);
      const FiniteDifferenceRates fd = DifferentiateNumerically(traj, t, 9.81, k);
      // Central differences with h = 1e-4: truncation ~h^2 |d3R| ~ 1e-7, and the
      // nested difference of w adds round-off ~eps/h^2 ~ 1e-8. 1e-5 covers both.
      EXPECT_LT((a.w_WD_D - fd.w).norm(), 1e-6) << traj.name() << " t=" << t;
      EXPECT_LT((a.dw_WD_D - fd.dw).norm(), 1e-5) << traj.name() << " t=" << t;
    }
  }
}

TEST(FeedforwardAttitude, HelixYawRateAppearsAsBodyRate) {
  // At the start of the helix (a_d horizontal, small tilt), the yaw rate pi dominates w_z.
  const AttitudeReference a = FeedforwardAttitude(PaperHelix().Evaluate(0.0), 9.81, Vec3d::Zero());
  EXPECT_NEAR(a.w_WD_D.z() * a.R_WD(2, 2), M_PI, 0.05);
}

TEST(RateDifferentiator, ConvergesToTheTrueRateWithTheFilterLag) {
  // GIVEN R_WD(t) = Rz(0.8 t) Rx(0.3 sin t), sampled at 100 Hz
  const double T = 0.01, tau = 0.005;
  const RateDifferentiator diff(T, tau);
  RateDifferentiatorState st;
  const auto R = [](double t) { return Mat3d(RotZ(0.8 * t) * RotX(0.3 * std::sin(t))); };
  AttitudeReference out;
  for (int k = 0; k <= 300; ++k) out = diff.Update(R(k * T), &st);
  const double t = 300 * T;
  // True body rate by a fine central difference.
  const Vec3d w_true = LogSO3(R(t - 1e-5).transpose() * R(t + 1e-5)) / 2e-5;
  // THEN the filtered backward difference lags by about T/2 + tau = 10 ms;
  // |dw| < 1.2 rad/s^2 here, so the error is below 1.2 * 0.01 = 0.012 rad/s.
  EXPECT_LT((out.w_WD_D - w_true).norm(), 0.012);
}

TEST(RateDifferentiator, StartsFromTheGivenRatesWithoutASpike) {
  // docs/errata.md, "Start-up": w_d = 0 at t = 0 with psi_d = pi t makes dw_d spike.
  const double T = 0.01;
  const RateDifferentiator diff(T, 0.005);
  RateDifferentiatorState st;
  const auto R = [](double t) { return Mat3d(RotZ(M_PI * t)); };
  diff.Initialize(AttitudeReference{R(0), Vec3d(0, 0, M_PI), Vec3d::Zero()}, &st);
  const AttitudeReference first = diff.Update(R(0), &st);
  const AttitudeReference second = diff.Update(R(T), &st);
  EXPECT_NEAR(first.w_WD_D.z(), M_PI, 1e-12);
  EXPECT_LT(second.dw_WD_D.norm(), 1e-9);  // constant rate: no spurious acceleration
  // Without initialisation the same signal gives a dw spike of order pi / (T + tau).
  RateDifferentiatorState cold;
  diff.Update(R(0), &cold);
  EXPECT_GT(diff.Update(R(T), &cold).dw_WD_D.norm(), 50.0);
}

}  // namespace
}  // namespace quadsmc
