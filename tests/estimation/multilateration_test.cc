#include "quadsmc/core/estimation/multilateration.h"

#include <array>
#include <vector>

#include <gtest/gtest.h>

#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

using testing::RandomUniform3;

// Noise-free ranges: Gauss-Newton converges quadratically to the exact root;
// 1e-9 m is ~1e6 eps on positions of a few metres (step_tolerance is 1e-10).
constexpr double kExact = 1e-9;

std::vector<double> Ranges(const std::vector<Vec3d>& anchors, const Vec3d& p) {
  std::vector<double> d;
  for (const Vec3d& a : anchors) d.push_back((p - a).norm());
  return d;
}

TEST(Multilateration, RecoversPositionExactlyFromNoiseFreeRanges) {
  // GIVEN 300 random non-coplanar layouts of 4 to 12 anchors in a 10 m box
  // and random tags inside and outside the hull
  Rng rng(21);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 4 + trial % 9;
    std::vector<Vec3d> anchors;
    for (int i = 0; i < n; ++i) anchors.push_back(RandomUniform3(&rng, -5.0, 5.0));
    const Vec3d p = RandomUniform3(&rng, -6.0, 6.0);
    const std::vector<double> d = Ranges(anchors, p);
    const MultilaterationResult r = Multilaterate(anchors, d);
    // THEN the exact position (random boxes are never degenerate at ratio 1e-3)
    ASSERT_EQ(r.status, MultilaterationStatus::kOk) << ToString(r.status) << " trial " << trial;
    EXPECT_LT((r.p_W - p).norm(), kExact) << "trial " << trial;
    EXPECT_LT(r.rms_residual, kExact);
    EXPECT_EQ(r.num_used, n);
  }
}

TEST(Multilateration, CollinearAnchorsFailClearly) {
  const std::vector<Vec3d> anchors{Vec3d(0, 0, 0), Vec3d(1, 1, 1), Vec3d(2, 2, 2), Vec3d(-3, -3, -3),
                                   Vec3d(5, 5, 5)};
  const MultilaterationResult r = Multilaterate(anchors, Ranges(anchors, Vec3d(1, 0, 2)));
  EXPECT_EQ(r.status, MultilaterationStatus::kCollinearAnchors);
  EXPECT_FALSE(Succeeded(r.status));
}

TEST(Multilateration, TooFewAnchorsOrMismatchedSpans) {
  const std::vector<Vec3d> anchors{Vec3d(0, 0, 0), Vec3d(4, 0, 0), Vec3d(0, 4, 3)};
  EXPECT_EQ(Multilaterate(anchors, Ranges(anchors, Vec3d(1, 1, 1))).status, MultilaterationStatus::kTooFewAnchors);
  const std::vector<Vec3d> four{Vec3d(0, 0, 0), Vec3d(4, 0, 0), Vec3d(0, 4, 3), Vec3d(1, 1, 4)};
  const std::vector<double> three{1.0, 2.0, 3.0};
  EXPECT_EQ(Multilaterate(four, three).status, MultilaterationStatus::kTooFewAnchors);
}

TEST(Multilateration, CoplanarAnchorsReportTheMirrorAmbiguity) {
  // GIVEN anchors in a tilted plane and a tag 1.2 m off it
  Rng rng(22);
  const Mat3d R = testing::RandomRotation(&rng, 1.0);
  std::vector<Vec3d> anchors;
  for (const Vec3d& a : {Vec3d(0, 0, 0), Vec3d(6, 0, 0), Vec3d(6, 5, 0), Vec3d(0, 5, 0), Vec3d(3, 2, 0)}) {
    anchors.push_back(R * a + Vec3d(1, 2, 3));
  }
  const Vec3d p = R * Vec3d(2.0, 1.5, -1.2) + Vec3d(1, 2, 3);
  const Vec3d mirror = R * Vec3d(2.0, 1.5, 1.2) + Vec3d(1, 2, 3);
  const std::vector<double> d = Ranges(anchors, p);
  // WHEN no prior is given THEN the status says so and both candidates are exact
  const MultilaterationResult amb = Multilaterate(anchors, d);
  EXPECT_EQ(amb.status, MultilaterationStatus::kCoplanarAmbiguous);
  const bool first_is_p = (amb.p_W - p).norm() < (amb.p_W - mirror).norm();
  EXPECT_LT(((first_is_p ? amb.p_W : amb.mirror_p_W) - p).norm(), kExact);
  EXPECT_LT(((first_is_p ? amb.mirror_p_W : amb.p_W) - mirror).norm(), kExact);
  // WHEN a prior on either side is given THEN that side's solution, exactly
  for (const Vec3d& side : {p, mirror}) {
    MultilaterationOptions opt;
    opt.has_prior = true;
    opt.prior_p_W = side + Vec3d(0.3, -0.2, 0.1);  // a rough prior, same side
    const MultilaterationResult r = Multilaterate(anchors, d, opt);
    EXPECT_EQ(r.status, MultilaterationStatus::kOk);
    EXPECT_LT((r.p_W - side).norm(), kExact);
  }
  // AND a prior lying in the plane does not resolve it
  MultilaterationOptions in_plane;
  in_plane.has_prior = true;
  in_plane.prior_p_W = anchors[4];
  EXPECT_EQ(Multilaterate(anchors, d, in_plane).status, MultilaterationStatus::kCoplanarAmbiguous);
}

TEST(Multilateration, SurvivesOneOutlier) {
  // GIVEN 8 anchors, ranges with sigma 0.134 m (eq. 38) and one range 1.5 m
  // long (NLOS), over 100 seeded trials with the outlier on each anchor
  Rng rng(23);
  std::vector<Vec3d> anchors;
  for (double z : {0.2, 2.8})
    for (double x : {-3.0, 3.0})
      for (double y : {-3.0, 3.0}) anchors.push_back(Vec3d(x, y, z));
  const MultilaterationOptions opt;
  int detected = 0;
  for (int trial = 0; trial < 100; ++trial) {
    // Tags inside the anchor volume (outside it, the vertical geometry is
    // poor enough that 1.5 m can be absorbed by moving the fix).
    const Vec3d p = RandomUniform3(&rng, -2.5, 2.5).cwiseProduct(Vec3d(1.0, 1.0, 0.4)) + Vec3d(0, 0, 1.5);
    std::vector<double> d = Ranges(anchors, p);
    for (double& di : d) di += opt.range_sigma_m * rng.Normal();
    const int bad = trial % 8;
    d[bad] += 1.5;
    const MultilaterationResult r = Multilaterate(anchors, d, opt);
    ASSERT_TRUE(Succeeded(r.status)) << ToString(r.status);
    if (r.status == MultilaterationStatus::kOutlierRejected) {
      EXPECT_EQ(r.rejected_anchor, bad);
      ++detected;
    }
    // THEN the fix is as good as a 7-anchor fix: it lies inside the 99.99%
    // ellipsoid of the reported covariance (chi2(3) quantile 21.1; 100 trials),
    // and within 0.6 m: 4 times the largest sqrt(trace(cov)) ~ 0.15 m of this
    // layout near its walls.
    const Vec3d e = r.p_W - p;
    EXPECT_LT(e.dot(r.covariance.inverse() * e), 21.1) << trial;
    EXPECT_LT(e.norm(), 0.6) << trial;
  }
  // 1.5 m is 11 sigma: every outlier should be found.
  EXPECT_EQ(detected, 100);
}

TEST(Multilateration, FourAnchorsNeverGuessWhichRangeIsBad) {
  // With 4 anchors the residual has one degree of freedom and every 3-subset
  // fits exactly, so a bad range cannot be identified. An outlier whose
  // residual shows must give kInconsistentRanges, never a "rejection"; one
  // that the geometry absorbs gives kOk with small residuals (undetectable).
  const std::vector<Vec3d> anchors{Vec3d(0, 0, 0.2), Vec3d(5, 0, 2.5), Vec3d(5, 4, 0.3), Vec3d(0, 4, 2.8)};
  Rng rng(26);
  const MultilaterationOptions opt;
  int inconsistent = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Vec3d p = RandomUniform3(&rng, 0.5, 3.5);
    std::vector<double> d = Ranges(anchors, p);
    d[static_cast<std::size_t>(trial % 4)] += 1.5;
    const MultilaterationResult r = Multilaterate(anchors, d, opt);
    EXPECT_NE(r.status, MultilaterationStatus::kOutlierRejected);
    if (r.status == MultilaterationStatus::kOk) {
      EXPECT_LE(r.rms_residual, opt.outlier_sigmas * opt.range_sigma_m);
    } else {
      // A few of these inconsistent problems also stall Gauss-Newton (a
      // flat valley of the cost): a failure status too, never a wrong "ok".
      EXPECT_TRUE(r.status == MultilaterationStatus::kInconsistentRanges ||
                  r.status == MultilaterationStatus::kNotConverged)
          << ToString(r.status);
      ++inconsistent;
    }
  }
  // Many are caught (1.5 m is 11 sigma), but with one redundant range a good
  // part is absorbed by the geometry: this is the reason to fly >= 5 anchors.
  EXPECT_GT(inconsistent, 20);
  std::printf("4 anchors: %d of 100 outliers flagged\n", inconsistent);
}

TEST(Multilateration, CovarianceMatchesMonteCarlo) {
  // The reported sigma^2 (J^T J)^-1 is the covariance of the Gauss-Newton fix
  // to first order. 2000 noisy fixes: each diagonal entry of the sample
  // covariance within 10% (the standard error of a variance from 2000
  // samples is sqrt(2/2000) = 3%, plus the second-order bias at sigma/rho ~ 4%).
  std::vector<Vec3d> anchors{Vec3d(0, 0, 0.2), Vec3d(6, 0, 2.8), Vec3d(6, 5, 0.3), Vec3d(0, 5, 2.6),
                             Vec3d(3, -1, 2.9), Vec3d(3, 6, 0.1)};
  const Vec3d p(2.5, 2.0, 1.2);
  const MultilaterationOptions opt;
  const MultilaterationResult ref = Multilaterate(anchors, Ranges(anchors, p), opt);
  Rng rng(24);
  Mat3d C = Mat3d::Zero();
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    std::vector<double> d = Ranges(anchors, p);
    for (double& di : d) di += opt.range_sigma_m * rng.Normal();
    const MultilaterationResult r = Multilaterate(anchors, d, opt);
    const Vec3d e = r.p_W - p;
    C += e * e.transpose() / n;
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(C(i, i) / ref.covariance(i, i), 1.0, 0.1) << i;
}

TEST(TrilaterateRectangle, Eq39IsExactForThePaperLayout) {
  // GIVEN the rectangular layout of eq. (37), tags below and above the anchors
  const RectangleLayout layout{.X0 = 5.6, .Y0 = 3.4, .Z0 = 2.5};
  const auto A = layout.Anchors();
  Rng rng(25);
  for (int trial = 0; trial < 200; ++trial) {
    const bool below = trial % 2 == 0;
    const Vec3d p(6.0 * rng.Uniform() - 0.2, 4.0 * rng.Uniform() - 0.3,
                  layout.Z0 + (below ? -1.0 : 1.0) * (0.1 + 2.0 * rng.Uniform()));
    std::array<double, 4> d;
    for (int i = 0; i < 4; ++i) d[i] = (p - A[i]).norm();
    const MultilaterationResult r = TrilaterateRectangle(layout, d, below);
    // THEN eq. (39) is exact (1e-9 m: a square root of ~10 m^2 near its root)
    ASSERT_EQ(r.status, MultilaterationStatus::kOk);
    EXPECT_LT((r.p_W - p).norm(), 1e-9);
    // AND the unused A3 agrees (the spare-station residual)
    EXPECT_LT(r.rms_residual, 1e-9);
    // AND the general solver, told the side, agrees
    MultilaterationOptions opt;
    opt.has_prior = true;
    opt.prior_p_W = Vec3d(2.8, 1.7, layout.Z0 + (below ? -1.0 : 1.0));
    const MultilaterationResult g = Multilaterate(A, d, opt);
    EXPECT_EQ(g.status, MultilaterationStatus::kOk);
    EXPECT_LT((g.p_W - p).norm(), kExact);
  }
}

TEST(TrilaterateRectangle, NegativeRadicandIsReported) {
  const RectangleLayout layout{.X0 = 4.0, .Y0 = 4.0, .Z0 = 2.0};
  // Ranges of 1 m from three corners 4 m apart cannot meet.
  const MultilaterationResult r = TrilaterateRectangle(layout, {1.0, 1.0, 1.0, 1.0}, true);
  EXPECT_EQ(r.status, MultilaterationStatus::kInconsistentRanges);
}

}  // namespace
}  // namespace quadsmc::estimation
