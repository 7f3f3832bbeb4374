#include "quadsmc/core/trajectory.h"

#include <gtest/gtest.h>

namespace quadsmc {
namespace {

// Checks v, a, j against central differences of p, v, a (h = 1e-5: truncation
// ~h^2 |d3|, round-off ~eps/h; 1e-6 bounds both for O(1) trajectories).
void ExpectConsistentDerivatives(const Trajectory& traj, double t, bool check_jerk = true) {
  const double h = 1e-5, kTol = 1e-6;
  const FlatReference m = traj.Evaluate(t - h), c = traj.Evaluate(t), p = traj.Evaluate(t + h);
  EXPECT_LT(((p.p_WD - m.p_WD) / (2 * h) - c.v_WD_W).norm(), kTol) << traj.name() << " t=" << t;
  EXPECT_LT(((p.v_WD_W - m.v_WD_W) / (2 * h) - c.a_WD_W).norm(), kTol) << traj.name() << " t=" << t;
  if (check_jerk) {
    EXPECT_LT(((p.a_WD_W - m.a_WD_W) / (2 * h) - c.j_WD_W).norm(), kTol) << traj.name() << " t=" << t;
    EXPECT_LT(((p.j_WD_W - m.j_WD_W) / (2 * h) - c.s_WD_W).norm(), 1e-5) << traj.name() << " t=" << t;
  }
  EXPECT_NEAR((p.yaw_rad - m.yaw_rad) / (2 * h), c.yaw_rate_radps, kTol);
}

TEST(Trajectory, PaperHelixAndCircleDerivativesAreConsistent) {
  for (double t : {0.0, 0.7, 3.3, 12.1}) {
    ExpectConsistentDerivatives(PaperHelix(), t);
    ExpectConsistentDerivatives(PaperVerticalCircle(), t);
  }
  const FlatReference r = PaperHelix().Evaluate(0.0);
  EXPECT_LT((r.p_WD - Vec3d(1, 0, 1)).norm(), 1e-15);  // Section 4.2.1: (cos t, sin t, 1 + t/5)
  EXPECT_DOUBLE_EQ(r.yaw_rate_radps, M_PI);
}

TEST(Trajectory, CorrectedRectangleIsContinuousAndClosed_ErratumE4) {
  const Trajectory rect = PaperRectangle();
  // The printed eq. (36) jumps by 1.5, 0.5 and 2.0 m at t = 8, 12, 16 s; the corrected one does not.
  for (double t : {4.0, 8.0, 12.0, 16.0}) {
    EXPECT_LT((rect.Evaluate(t - 1e-9).p_WD - rect.Evaluate(t).p_WD).norm(), 1e-8) << t;
  }
  EXPECT_LT((rect.Evaluate(4.0).p_WD - Vec3d(0, 0, 2)).norm(), 1e-12);
  EXPECT_LT((rect.Evaluate(20.0).p_WD - Vec3d(0, 0, 2)).norm(), 1e-12);  // back at the first corner
  EXPECT_NEAR(rect.Evaluate(10.0).v_WD_W.norm(), 0.5, 1e-12);            // 0.5 m/s along every side
  for (double t : {1.0, 5.0, 9.0, 13.0, 17.0}) ExpectConsistentDerivatives(rect, t, false);
}

TEST(Trajectory, WaypointsStopAtEveryWaypointAndAreSmooth) {
  for (bool snap : {false, true}) {
    WaypointTrajectory w;
    w.t_s = {0.0, 2.0, 5.0};
    w.p_WD = {Vec3d(0, 0, 1), Vec3d(1, 2, 2), Vec3d(-1, 0, 1.5)};
    w.yaw_rad = {0.0, 1.0, 0.0};
    w.minimum_snap = snap;
    const Trajectory traj(w, snap ? "min_snap" : "min_jerk");
    for (std::size_t i = 0; i < w.t_s.size(); ++i) {
      const FlatReference r = traj.Evaluate(w.t_s[i]);
      EXPECT_LT((r.p_WD - w.p_WD[i]).norm(), 1e-12);
      EXPECT_LT(r.v_WD_W.norm(), 1e-12);
      EXPECT_LT(r.a_WD_W.norm(), 1e-12);
      if (snap) {
        EXPECT_LT(r.j_WD_W.norm(), 1e-12);
      }
    }
    for (double t : {0.4, 1.5, 2.6, 4.1}) ExpectConsistentDerivatives(traj, t);
  }
}

TEST(Trajectory, SampledSplinePassesThroughItsSamples) {
  const std::vector<double> t = {0.0, 1.0, 2.5, 3.0, 4.0};
  const std::vector<Vec3d> p = {Vec3d(0, 0, 1), Vec3d(1, 0, 1), Vec3d(1, 1, 1.5), Vec3d(0.5, 1, 1), Vec3d(0, 0, 1)};
  const std::vector<double> yaw = {0, 0.2, 0.4, 0.2, 0};
  const Trajectory traj(SampledTrajectory(t, p, yaw), "spline");
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_LT((traj.Evaluate(t[i]).p_WD - p[i]).norm(), 1e-12);
  for (double s : {0.5, 1.7, 2.8, 3.5}) ExpectConsistentDerivatives(traj, s, false);
  // Natural spline: zero curvature at the ends.
  EXPECT_LT(traj.Evaluate(1e-9).a_WD_W.norm(), 1e-6);
}

TEST(Trajectory, AttitudeReferenceOfEq35_ErratumE3) {
  const Trajectory printed = PaperAttitudeReference(true);
  const Trajectory proper = PaperAttitudeReference(false);
  for (double t : {0.0, 0.3, 1.7}) {
    EXPECT_NEAR(printed.EvaluateAttitude(t).R_WD.determinant(), -1.0, 1e-12);  // a reflection
    const AttitudeReference a = proper.EvaluateAttitude(t);
    EXPECT_TRUE(IsRotation(a.R_WD, 1e-12));
    EXPECT_LT((a.R_WD - RotZ(M_PI * t) * RotX(-M_PI / 2)).norm(), 1e-12);
    // The stated body rate against a central difference.
    const double h = 1e-6;
    const Vec3d w_fd = LogSO3(proper.EvaluateAttitude(t - h).R_WD.transpose() * proper.EvaluateAttitude(t + h).R_WD) / (2 * h);
    EXPECT_LT((w_fd - a.w_WD_D).norm(), 1e-8);
  }
  // A 90 degree initial error from R = I.
  EXPECT_NEAR(RotationAngle(proper.EvaluateAttitude(0.0).R_WD), M_PI / 2, 1e-12);
}

}  // namespace
}  // namespace quadsmc

namespace quadsmc {
namespace {

TEST(Trajectory, EvaluatePositionEqualsEvaluate) {
  WaypointTrajectory w;
  w.t_s = {0.0, 2.0};
  w.p_WD = {Vec3d(0, 0, 1), Vec3d(1, 2, 2)};
  w.yaw_rad = {0.0, 1.0};
  VerticalCircleTrajectory c;
  c.plane_azimuth_rad = 0.7;
  for (const Trajectory& traj : {PaperHelix(), Trajectory(c), PaperRectangle(), Trajectory(w)}) {
    for (double t : {0.0, 0.37, 1.9, 7.3}) {
      // Same formulas evaluated in a different order: a few ulps of O(1) numbers.
      EXPECT_LT((traj.EvaluatePosition(t) - traj.Evaluate(t).p_WD).norm(), 1e-14) << traj.name() << " " << t;
    }
  }
}

TEST(Trajectory, InnerRatePositionsEqualEvaluatePosition) {
  // GIVEN every kind of position reference and a 1 kHz / 100 Hz loop
  WaypointTrajectory w;
  w.t_s = {0.0, 2.0};
  w.p_WD = {Vec3d(0, 0, 1), Vec3d(1, 2, 2)};
  w.yaw_rad = {0.0, 1.0};
  VerticalCircleTrajectory c;
  c.plane_azimuth_rad = 0.7;
  c.radius_m = 1.5;
  c.omega_radps = 2.3;
  constexpr double kDt = 1e-3;
  constexpr long kSteps = 20000;
  for (const Trajectory& traj : {PaperHelix(), Trajectory(c), PaperRectangle(), Trajectory(w)}) {
    InnerRatePositions positions(traj, kDt, 10);
    // WHEN sampled at every step, in order, and again at scattered steps out of order
    // THEN each sample is p_d(k dt) to a few ulps: the phase w k dt is formed as
    // w k0 dt + w j dt, whose rounding differs by up to ulp(w t) (4e-15 at
    // w t = 46, the largest phase here), times the radius (<= 1.5), plus four
    // rounded products of O(1): 1e-14 (1 + w t) m covers both.
    const auto check = [&](long k) {
      const double t = static_cast<double>(k) * kDt;
      const double err = (positions.At(k) - traj.EvaluatePosition(t)).norm();
      EXPECT_LT(err, 1e-14 * (1.0 + 2.3 * t)) << traj.name() << " k " << k;
    };
    for (long k = 0; k < kSteps; ++k) check(k);
    for (long k : {19999L, 5L, 12345L, 0L, 12340L, 7L}) check(k);
  }
}

}  // namespace
}  // namespace quadsmc
