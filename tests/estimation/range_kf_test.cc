#include "quadsmc/core/estimation/range_kf.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

using testing::ChiSquareInterval;

TEST(RangeKf, SteadyStateVarianceSolvesTheRiccatiEquation) {
  // GIVEN the paper's q = 1e-4, r = 0.018 (eq. 38). The scalar Riccati
  // equation of a random walk, with predicted variance m = P + q and
  // P = m r / (m + r), has the fixed point m = (q + sqrt(q^2 + 4 q r)) / 2.
  const RangeKf kf;
  RangeKfState s;
  kf.Update(&s, 0, 3.0);
  for (int k = 0; k < 2000; ++k) {
    kf.Predict(&s);
    kf.Update(&s, 0, 3.0);
  }
  const double q = 1e-4;
  const double r = 0.018;
  const double m = 0.5 * (q + std::sqrt(q * q + 4.0 * q * r));
  // 1e-12: the iteration contracts by r/(m+r) ~ 0.93 per step; 2000 steps.
  EXPECT_NEAR(s.var[0], m * r / (m + r), 1e-12);
}

TEST(RangeKf, ErrorsMatchTheFilterVariance) {
  // GIVEN a true range that random-walks with q and measurements with r, as
  // eq. (38) assumes, WHEN filtered for 20000 steps, THEN sum e^2 / P over the
  // steady state is in the chi2(n) 99.9% interval. Errors of a KF at steady
  // state are correlated over ~1/(1 - 0.93) = 14 steps, so we use every 50th.
  const RangeKf kf;
  RangeKfState s;
  Rng rng(31);
  double truth = 4.0;
  kf.Update(&s, 2, truth + std::sqrt(0.018) * rng.Normal());
  double sum = 0.0;
  int n = 0;
  for (int k = 1; k <= 20000; ++k) {
    truth += std::sqrt(1e-4) * rng.Normal();
    kf.Predict(&s);
    kf.Update(&s, 2, truth + std::sqrt(0.018) * rng.Normal());
    if (k > 500 && k % 50 == 0) {
      const double e = s.dis[2] - truth;
      sum += e * e / s.var[2];
      ++n;
    }
  }
  const auto ci = ChiSquareInterval(n, 1e-3);
  EXPECT_GT(sum, ci.lo);
  EXPECT_LT(sum, ci.hi);
  // AND the filter beats the raw measurement: steady-state sigma 0.041 m vs 0.134 m
  EXPECT_LT(std::sqrt(s.var[2]), 0.5 * std::sqrt(0.018));
}

TEST(RangeKf, GateKeepsNlosOutliersOut) {
  RangeKfParams p;
  p.gate_sigmas = 4.0;
  const RangeKf kf(p);
  RangeKfState s;
  for (int k = 0; k < 100; ++k) {
    kf.Predict(&s);
    kf.Update(&s, 0, 2.0);
  }
  kf.Predict(&s);
  EXPECT_EQ(kf.Update(&s, 0, 3.5), RangeKfResult::kGated);  // 1.5 m in ~0.14 m innovation sigma
  EXPECT_NEAR(s.dis[0], 2.0, 1e-12);
  EXPECT_EQ(kf.Update(&s, 0, 2.05), RangeKfResult::kFused);
  // Anchors are independent: anchor 1 is untouched.
  EXPECT_FALSE(s.initialised[1]);
}

}  // namespace
}  // namespace quadsmc::estimation
