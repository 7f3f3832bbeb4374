#include "quadsmc/core/so3.h"

#include <random>

#include <gtest/gtest.h>

namespace quadsmc {
namespace {

// 1e-12 (about 4500 eps): well above the round-off of a few 3x3 products on vectors of norm <= 3
// (tens of eps), and still twelve orders below the O(1) error of any wrong formula.
constexpr double kTol = 1e-12;

Vec3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

TEST(So3, HatVeeAreInverse) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Vec3d w = 3.0 * RandomUnit(rng);
    EXPECT_LT((Vee(Hat(w)) - w).norm(), kTol);
    const Vec3d v = RandomUnit(rng);
    EXPECT_LT((Hat(w) * v - w.cross(v)).norm(), kTol);
  }
}

TEST(So3, ExpLogIdentitiesAcrossAngleRegimes) {
  // GIVEN angles at 0, tiny, generic and within 1e-6 of pi, on seeded random axes
  std::mt19937_64 rng(2);
  const double angles[] = {0.0, 1e-9, 1e-6, 1e-4, 0.3, 1.0, 2.0, 3.0, M_PI - 1e-3, M_PI - 1e-6};
  for (double theta : angles) {
    for (int i = 0; i < 50; ++i) {
      const Vec3d phi = theta * RandomUnit(rng);
      const Mat3d R = ExpSO3(phi);
      // THEN exp lands on SO(3) and log inverts it
      EXPECT_TRUE(IsRotation(R, 1e-12)) << theta;
      const Vec3d back = LogSO3(R);
      // Near pi the log is conditioned like 1/sin(theta); the near-pi branch
      // recovers the axis from the symmetric part to ~sqrt(eps) ~ 1e-8.
      const double tol = theta > 3.0 ? 1e-7 : kTol;
      EXPECT_LT((back - phi).norm(), tol) << "theta " << theta;
      EXPECT_LT((ExpSO3(back) - R).norm(), 1e-12) << theta;
    }
  }
}

TEST(So3, ExpMatchesEigenAngleAxis) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Vec3d axis = RandomUnit(rng);
    const double theta = std::uniform_real_distribution<double>(0.0, M_PI)(rng);
    const Mat3d ref = Eigen::AngleAxisd(theta, axis).toRotationMatrix();
    EXPECT_LT((ExpSO3<double>(theta * axis) - ref).norm(), kTol);
  }
}

TEST(So3, LogOfRandomRotationsHasPrincipalAngle) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 200; ++i) {
    const Mat3d R = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    const Vec3d phi = LogSO3(R);
    EXPECT_LE(phi.norm(), M_PI + 1e-12);
    EXPECT_LT((ExpSO3(phi) - R).norm(), 1e-9);
    EXPECT_NEAR(RotationAngle(R), phi.norm(), 1e-9);
  }
}

TEST(So3, ReorthonormaliseStepRemovesSmallDrift) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1e-6);
  for (int i = 0; i < 50; ++i) {
    const Mat3d R = ExpSO3<double>(2.0 * RandomUnit(rng));
    Mat3d drifted = R;
    for (int k = 0; k < 9; ++k) drifted(k / 3, k % 3) += n(rng);
    const double before = (drifted.transpose() * drifted - Mat3d::Identity()).norm();
    const Mat3d fixed = ReorthonormaliseStep(drifted);
    const double after = (fixed.transpose() * fixed - Mat3d::Identity()).norm();
    // Newton for the polar factor is quadratic: error 1e-6 -> ~1e-12.
    EXPECT_LT(after, 10.0 * before * before + 1e-15);
    // and lands on the polar factor to second order in the drift.
    EXPECT_LT((fixed - ProjectToSO3(drifted)).norm(), 10.0 * before * before + 1e-15);
  }
}

TEST(So3, IsRotationRejectsReflectionsAndScaledMatrices) {
  Mat3d reflection = Mat3d::Identity();
  reflection(2, 2) = -1.0;
  EXPECT_FALSE(IsRotation(reflection));
  EXPECT_FALSE(IsRotation(1.01 * Mat3d::Identity()));
  Mat3d nan = Mat3d::Identity();
  nan(0, 1) = std::nan("");
  EXPECT_FALSE(IsRotation(nan));
  EXPECT_TRUE(IsRotation(RotZ(0.3) * RotX(-M_PI / 2)));
}

}  // namespace
}  // namespace quadsmc
