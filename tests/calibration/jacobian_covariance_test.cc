#include "quadsmc/calibration/jacobian_covariance.h"

#include <cmath>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "quadsmc/core/estimation/random.h"

namespace quadsmc::calibration {
namespace {

// r_i = (a + b x_i - y_i) / sigma: a linear model, so (J^T J)^-1 is exact.
struct LineResidual {
  LineResidual(double x, double y, double sigma) : x_(x), y_(y), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = (a[0] + b[0] * x_ - y_) / sigma_;
    return true;
  }
  static ceres::CostFunction* Create(double x, double y, double sigma) {
    return new ceres::AutoDiffCostFunction<LineResidual, 1, 1, 1>(new LineResidual(x, y, sigma));
  }
  const double x_, y_, sigma_;
};

TEST(JacobianCovariance, EqualsTheClosedFormOfALinearFitAndItsWeightedForm) {
  // GIVEN a straight-line fit with known design
  estimation::Rng rng(3);
  double a = 0.0, b = 0.0;
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> first, second;
  Eigen::Matrix2d H1 = Eigen::Matrix2d::Zero(), H2 = Eigen::Matrix2d::Zero();
  for (int i = 0; i < 40; ++i) {
    const double x = 0.25 * i, sigma = 0.1;
    (i < 20 ? first : second)
        .push_back(problem.AddResidualBlock(LineResidual::Create(x, 1.0 + 2.0 * x + 0.1 * rng.Normal(), sigma), nullptr,
                                            &a, &b));
    const Eigen::Vector2d j(1.0 / sigma, x / sigma);
    (i < 20 ? H1 : H2) += j * j.transpose();
  }
  // WHEN the covariance is computed unweighted and with the second half weighted 1/4
  const JacobianCovariance c = ComputeJacobianCovariance(problem, {&a, &b});
  const JacobianCovariance w = ComputeJacobianCovariance(problem, {&a, &b}, {{first, 1.0}, {second, 0.25}});
  // THEN both equal the closed forms (H^-1), to rounding (1e-12 relative: a 2x2 eigensolve)
  ASSERT_TRUE(c.ok && w.ok);
  const Eigen::Matrix2d C = (H1 + H2).inverse(), Cw = (H1 + 0.25 * H2).inverse();
  EXPECT_LT((c.C - C).norm(), 1e-12 * C.norm());
  EXPECT_LT((w.C - Cw).norm(), 1e-12 * Cw.norm());
  EXPECT_DOUBLE_EQ(c.Sigma(&b, 0), std::sqrt(C(1, 1)));
}

TEST(JacobianCovariance, ReportsARankDeficientProblem) {
  // a and b enter only as a + b: their difference is unobservable
  double a = 0.0, b = 0.0;
  ceres::Problem problem;
  for (int i = 0; i < 5; ++i) problem.AddResidualBlock(LineResidual::Create(1.0, 2.0, 0.1), nullptr, &a, &b);
  EXPECT_FALSE(ComputeJacobianCovariance(problem, {&a, &b}).ok);
}

TEST(IntegratedAutocorrelationTime, MatchesTheAr1ClosedForm) {
  // GIVEN AR(1) series e_k = phi e_{k-1} + w_k, whose tau is (1 + phi) / (1 - phi)
  for (double phi : {0.0, 0.5, 0.9}) {
    estimation::Rng rng(11);
    std::vector<double> e(20000);
    double v = 0.0;
    for (double& x : e) x = v = phi * v + rng.Normal();
    const double tau = IntegratedAutocorrelationTime(e);
    const double expect = (1.0 + phi) / (1.0 - phi);
    // The truncated sum of sample autocorrelations has a relative spread of
    // about sqrt(2 (2M + 1) / n) with M ~ 3 tau lags summed: ~10 % at
    // phi = 0.9 (tau = 19, n = 20000); 20 % plus the one-lag bias for white noise.
    EXPECT_NEAR(tau, expect, 0.2 * expect + 0.05) << phi;
    EXPECT_GE(tau, 1.0);
  }
}

}  // namespace
}  // namespace quadsmc::calibration
