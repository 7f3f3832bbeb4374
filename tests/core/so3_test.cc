// The property suite of the SO(3) module (quadsmc/core/so3.h): identities of
// every map over seeded random inputs and every angle regime, analytic
// derivatives against finite differences, and the small-angle and near-pi
// branches continuous across their switch points.
#include "quadsmc/core/so3.h"

#include <cmath>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "quadsmc/core/estimation/random.h"

namespace quadsmc {
namespace {

using estimation::Rng;

// 1e-12 (about 4500 eps): well above the round-off of a few 3x3 products on vectors of norm <= 3
// (tens of eps), and still twelve orders below the O(1) error of any wrong formula.
constexpr double kSo3Tol = 1e-12;

Vec3d RandomUnit(Rng& rng) {
  Vec3d v;
  for (int i = 0; i < 3; ++i) v[i] = rng.Normal();
  return v.normalized();
}

// Uniform on SO(3): a normalised 4-d standard normal is uniform on the unit quaternions.
Mat3d RandomRotation(Rng& rng) {
  Eigen::Vector4d q;
  for (int i = 0; i < 4; ++i) q[i] = rng.Normal();
  return Eigen::Quaterniond(q.normalized()).toRotationMatrix();
}

TEST(So3, HatVeeAreInverse) {
  Rng rng(1);
  for (int i = 0; i < 100; ++i) {
    const Vec3d w = 3.0 * RandomUnit(rng);
    EXPECT_LT((Vee(Hat(w)) - w).norm(), kSo3Tol);
    const Vec3d v = RandomUnit(rng);
    EXPECT_LT((Hat(w) * v - w.cross(v)).norm(), kSo3Tol);
  }
}

TEST(So3, ExpLogIdentitiesAcrossAngleRegimes) {
  // GIVEN angles at 0, tiny, generic and within 1e-6 of pi, on seeded random axes
  Rng rng(2);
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
      const double tol = theta > 3.0 ? 1e-7 : kSo3Tol;
      EXPECT_LT((back - phi).norm(), tol) << "theta " << theta;
      EXPECT_LT((ExpSO3(back) - R).norm(), 1e-12) << theta;
    }
  }
}

TEST(So3, ExpMatchesEigenAngleAxis) {
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    const Vec3d axis = RandomUnit(rng);
    const double theta = M_PI * rng.Uniform();
    const Mat3d ref = Eigen::AngleAxisd(theta, axis).toRotationMatrix();
    EXPECT_LT((ExpSO3<double>(theta * axis) - ref).norm(), kSo3Tol);
  }
}

TEST(So3, LogOfRandomRotationsHasPrincipalAngle) {
  Rng rng(4);
  for (int i = 0; i < 200; ++i) {
    const Mat3d R = RandomRotation(rng);
    const Vec3d phi = LogSO3(R);
    EXPECT_LE(phi.norm(), M_PI + 1e-12);
    EXPECT_LT((ExpSO3(phi) - R).norm(), 1e-9);
    EXPECT_NEAR(RotationAngle(R), phi.norm(), 1e-9);
  }
}

TEST(So3, RightJacobianFirstOrder) {
  // Exp(phi + d) ~ Exp(phi) Exp(J_r d): the error is O(|d|^2) = 1e-12 for |d| = 1e-6,
  // checked at the series branch and away from it.
  Rng rng(16);
  for (double scale : {0.0, 1e-6, 1e-3, 0.5, 2.0, 3.0}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vec3d phi = scale * RandomUnit(rng);
      Vec3d d;
      for (int i = 0; i < 3; ++i) d[i] = 1e-6 * rng.Normal();
      const Mat3d lhs = ExpSO3(Vec3d(phi + d));
      const Mat3d rhs = ExpSO3(phi) * ExpSO3(Vec3d(RightJacobianSO3(phi) * d));
      EXPECT_LT((lhs - rhs).norm(), 1e-11) << scale;
    }
  }
}

TEST(So3, RightJacobianMatchesCentralDifferences) {
  // Column i of J_r is d/dh Log(Exp(phi)^T Exp(phi + h e_i)) at h = 0. With h = 1e-5 the
  // central difference has truncation error ~h^2 |f'''| ~ 1e-10 and round-off ~eps / h ~ 2e-11;
  // 1e-8 leaves a margin of 100 and is 1e-8 of the entries (~0.5..1).
  constexpr double kH = 1e-5;
  Rng rng(18);
  for (double scale : {0.0, 1e-3, 0.5, 2.0, 3.0}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vec3d phi = scale * RandomUnit(rng);
      const Mat3d Rt = ExpSO3(phi).transpose();
      Mat3d J_fd;
      for (int i = 0; i < 3; ++i) {
        const Vec3d e = kH * Vec3d::Unit(i);
        J_fd.col(i) = (LogSO3(Rt * ExpSO3(Vec3d(phi + e))) - LogSO3(Rt * ExpSO3(Vec3d(phi - e)))) / (2.0 * kH);
      }
      EXPECT_LT((RightJacobianSO3(phi) - J_fd).norm(), 1e-8) << scale;
    }
  }
}

TEST(So3, QuaternionExpMatchesRotationExp) {
  Rng rng(17);
  for (double scale : {0.0, 1e-9, 1e-5, 0.1, 1.0, 3.1}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vec3d phi = scale * RandomUnit(rng);
      const Eigen::Quaterniond q = QuaternionExp(phi);
      EXPECT_NEAR(q.norm(), 1.0, 1e-15);
      EXPECT_LT((q.toRotationMatrix() - ExpSO3(phi)).norm(), 1e-14) << scale;
    }
  }
}

// GIVEN rotation vectors in every regime (0, the series branch below 1e-4, the closed form)
// WHEN QuaternionExp runs on Ceres Jets seeded with the identity THEN the value is the double
// result and the derivative part matches central differences of the double function.
TEST(So3, QuaternionExpIsJetSafe) {
  using Jet = ceres::Jet<double, 3>;
  Rng rng(29);
  // h = 1e-6: truncation ~h^2 |q'''| / 6 ~ 1e-13, round-off ~eps / h ~ 2e-10; 1e-8 is above both
  // and far below the O(0.1) error of a wrong or missing derivative.
  constexpr double kH = 1e-6;
  for (double scale : {0.0, 1e-6, 0.99e-4, 1.01e-4, 0.3, 2.5}) {
    const Vec3d phi = scale * RandomUnit(rng);
    Vec3<Jet> phi_jet;
    for (int i = 0; i < 3; ++i) phi_jet[i] = Jet(phi[i], i);
    const Eigen::Quaternion<Jet> q = QuaternionExp<Jet>(phi_jet);
    const Eigen::Vector4d q_d = QuaternionExp(phi).coeffs();
    for (int k = 0; k < 4; ++k) {
      // The value part runs the double operations; 4e-16 (two ulps of 1) allows a reordered sum.
      EXPECT_NEAR(q.coeffs()[k].a, q_d[k], 4e-16) << scale;
      for (int i = 0; i < 3; ++i) {
        const Vec3d e = kH * Vec3d::Unit(i);
        const double fd =
            (QuaternionExp(Vec3d(phi + e)).coeffs()[k] - QuaternionExp(Vec3d(phi - e)).coeffs()[k]) / (2 * kH);
        EXPECT_NEAR(q.coeffs()[k].v[i], fd, 1e-8) << "scale " << scale << " coefficient " << k << " along " << i;
      }
    }
  }
}

// GIVEN an angle at which a map switches formula, THEN its values at theta (1 - 1e-9) (one
// branch), theta (1 + 1e-9) and theta (1 + 3e-9) (the other) lie on one line: the second
// difference f(a2) - 2 f(a) + f(b) removes the slope and leaves the jump between the branches
// plus f'' step^2 (below 1e-19 here) and the round-off of the three values. A wrong series
// coefficient would leave a jump of the size of its first wrong term instead.
template <typename F>
double JumpAcross(double theta, const Vec3d& axis, F f) {
  const auto b = f(Vec3d(theta * (1.0 - 1e-9) * axis));
  const auto a = f(Vec3d(theta * (1.0 + 1e-9) * axis));
  const auto a2 = f(Vec3d(theta * (1.0 + 3e-9) * axis));
  return (a2 - 2.0 * a + b).norm();
}

TEST(So3, SmallAngleAndNearPiBranchesAreContinuous) {
  Rng rng(19);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3d n = RandomUnit(rng);
    // Exp switches at theta = 0.05; entries O(1) round to ~1e-16 each. A wrong theta^4
    // coefficient would jump by ~0.05^4 / 120 ~ 5e-8.
    EXPECT_LT(JumpAcross(0.05, n, [](const Vec3d& p) { return Mat3d(ExpSO3(p)); }), 1e-14);
    // Log switches at 1e-4 (values ~1e-4, round-off ~1e-19) and at pi - 1e-3, where the
    // exact branch divides by sin(theta) ~ 1e-3, so its round-off is ~eps / 1e-3 ~ 2e-13.
    const auto log = [](const Vec3d& p) { return LogSO3(ExpSO3(p)); };
    EXPECT_LT(JumpAcross(1e-4, n, log), 1e-15);
    EXPECT_LT(JumpAcross(M_PI - 1e-3, n, log), 1e-8);
    // J_r and the quaternion exponential switch at 1e-4. J_r's exact branch computes
    // (1 - cos t)/t^2 with cancellation, error ~eps / t^2 ~ 2e-8, times |hat(phi)| = 1e-4:
    // ~2e-12. A missing t^2 term would jump by t^2 / 24 * 1e-4 ~ 4e-14 only, so the
    // series' terms are checked against the exact value in the next test, where that is accurate.
    EXPECT_LT(JumpAcross(1e-4, n, [](const Vec3d& p) { return Mat3d(RightJacobianSO3(p)); }), 1e-11);
    EXPECT_LT(JumpAcross(1e-4, n, [](const Vec3d& p) { return QuaternionExp(p).coeffs(); }), 1e-15);
  }
}

TEST(So3, RightJacobianSeriesMatchesTheExactFormulaWhereItIsAccurate) {
  // At t = 1e-2 both closed forms lose only ~eps / t^2 ~ 2e-12 to cancellation, and the
  // series truncated after t^2 misses t^4/720 ~ 1.4e-11: evaluated there, it must agree with
  // the exact J_r to ~2e-11 times |hat(phi)|^2 <= 1e-4. A wrong t^2 coefficient differs by
  // >= t^2 / 120 * t ~ 8e-9.
  Rng rng(20);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3d phi = 1e-2 * RandomUnit(rng);
    const double t2 = phi.squaredNorm();
    const Mat3d K = Hat(phi);
    const Mat3d series = Mat3d::Identity() - (0.5 - t2 / 24.0) * K + (1.0 / 6.0 - t2 / 120.0) * K * K;
    EXPECT_LT((series - RightJacobianSO3(phi)).norm(), 1e-12);
  }
}

TEST(So3, ReorthonormaliseStepRemovesSmallDrift) {
  Rng rng(5);
  for (int i = 0; i < 50; ++i) {
    const Mat3d R = ExpSO3<double>(2.0 * RandomUnit(rng));
    Mat3d drifted = R;
    for (int k = 0; k < 9; ++k) drifted(k / 3, k % 3) += 1e-6 * rng.Normal();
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

TEST(So3, BodyRatesOfAKnownMotion) {
  // GIVEN R(t) = R0 Exp(w t + a t^2 / 2), whose derivatives at t = 0 are exactly
  // dR = R0 hat(w) and ddR = R0 (hat(a) + hat(w)^2) (the series of Exp to second order)
  // THEN the body rates at t = 0 are w and a (d/dt (J_r(phi) phi') = phi'' + O(phi) there).
  Rng rng(21);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3d R0 = RandomRotation(rng);
    const Vec3d w = 2.0 * RandomUnit(rng);
    const Vec3d a = 5.0 * RandomUnit(rng);
    const BodyRates r = BodyRatesFromDerivatives(R0, R0 * Hat(w), R0 * (Hat(a) + Hat(w) * Hat(w)));
    EXPECT_LT((r.w_AB_B - w).norm(), kSo3Tol);
    EXPECT_LT((r.dw_AB_B - a).norm(), kSo3Tol);
  }
}

// x(t) = v + d t + dd t^2 / 2 evaluated as a double.
double At(const Taylor2& x, double t) { return x.v + x.d * t + 0.5 * x.dd * t * t; }

TEST(So3, Taylor2ArithmeticMatchesCentralDifferences) {
  // GIVEN random quadratic inputs pushed through every Taylor2 operation at once
  // (a normalised cross product of trigonometric, square-root and reciprocal terms),
  // THEN d and dd match central differences of the same expression in doubles. With
  // h = 1e-3 and O(1..10) derivatives: first derivative error ~h^2 |f'''| / 6 ~ 1e-5,
  // second ~h^2 |f''''| / 12 + 4 eps / h^2 ~ 1e-5; a wrong product or chain rule is O(1).
  constexpr double kH = 1e-3;
  Rng rng(22);
  const auto expr_t = [](const std::array<Taylor2, 4>& x) {
    const Taylor2Vec3 a = {Cos(x[0]), Sin(x[1]), Sqrt(x[2])};
    const Taylor2Vec3 b = {x[3], Inverse(x[2]), x[0] * x[1] - x[3]};
    return Normalized(Cross(a, b));
  };
  const auto expr_d = [](const std::array<double, 4>& x) {
    const Vec3d a(std::cos(x[0]), std::sin(x[1]), std::sqrt(x[2]));
    const Vec3d b(x[3], 1.0 / x[2], x[0] * x[1] - x[3]);
    return Vec3d(a.cross(b).normalized());
  };
  for (int trial = 0; trial < 50; ++trial) {
    std::array<Taylor2, 4> x;
    for (auto& xi : x) xi = {rng.Normal(), rng.Normal(), rng.Normal()};
    x[2].v = 1.0 + rng.Uniform();  // sqrt and 1/x away from 0
    const auto eval = [&](double t) {
      std::array<double, 4> xt;
      for (int i = 0; i < 4; ++i) xt[i] = At(x[i], t);
      return expr_d(xt);
    };
    const Taylor2Vec3 f = expr_t(x);
    const Vec3d f0 = eval(0.0), fp = eval(kH), fm = eval(-kH);
    const Vec3d d_fd = (fp - fm) / (2.0 * kH);
    const Vec3d dd_fd = (fp - 2.0 * f0 + fm) / (kH * kH);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(f[i].v, f0[i], kSo3Tol);
      EXPECT_NEAR(f[i].d, d_fd[i], 1e-4 * (1.0 + std::abs(d_fd[i])));
      EXPECT_NEAR(f[i].dd, dd_fd[i], 1e-3 * (1.0 + std::abs(dd_fd[i])));
    }
  }
}

}  // namespace
}  // namespace quadsmc
