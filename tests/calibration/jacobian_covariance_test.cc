#include "quadsmc/calibration/jacobian_covariance.h"

#include <cmath>

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "quadsmc/core/estimation/random.h"
#include "tests/common/random_states.h"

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

// r = (R(q) u + p - y) / sigma, a rotated and shifted point: a nuisance pose
// (q on the quaternion manifold, p) per residual group, and a shared offset c.
struct PosePointResidual {
  PosePointResidual(const Eigen::Vector3d& u, const Eigen::Vector3d& y, double sigma) : u_(u), y_(y), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* q, const T* p, const T* c, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> Q(q);
    const Eigen::Matrix<T, 3, 1> x = Q * u_.cast<T>();
    for (int k = 0; k < 3; ++k) r[k] = (x[k] + p[k] + c[k] - T(y_[k])) / T(sigma_);
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector3d& u, const Eigen::Vector3d& y, double sigma) {
    return new ceres::AutoDiffCostFunction<PosePointResidual, 3, 4, 3, 3>(new PosePointResidual(u, y, sigma));
  }
  const Eigen::Vector3d u_, y_;
  const double sigma_;
};

// Poses that each see a few points, with a prior on each position (the offset
// c trades with every position otherwise): an interest block c coupled to
// many nuisance blocks, as a trajectory's keyframes are coupled to anchors.
struct PoseProblem {
  explicit PoseProblem(int n_poses) : q(n_poses), p(n_poses) {
    estimation::Rng rng(5);
    for (int i = 0; i < n_poses; ++i) {
      q[i] = Eigen::Quaterniond(test::RandomRotation(rng, 3.0));
      p[i] = test::NormalVec3(rng);
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d u = test::NormalVec3(rng);
        problem.AddResidualBlock(PosePointResidual::Create(u, q[i] * u + p[i], 0.1), nullptr, q[i].coeffs().data(),
                                 p[i].data(), c.data());
      }
      problem.SetManifold(q[i].coeffs().data(), new ceres::EigenQuaternionManifold);
      problem.AddResidualBlock(new ceres::NormalPrior(Eigen::Matrix3d::Identity() / 0.5, p[i]), nullptr, p[i].data());
    }
    problem.AddParameterBlock(&scale, 1);
    problem.SetParameterBlockConstant(&scale);  // constant: stays out of both covariances
  }
  // Reference: the c block of the inverse of the whole dense J^T J.
  Eigen::Matrix3d DenseMarginal() {
    std::vector<double*> order;
    for (std::size_t i = 0; i < q.size(); ++i) {
      order.push_back(q[i].coeffs().data());
      order.push_back(p[i].data());
    }
    order.push_back(c.data());
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = order;
    ceres::CRSMatrix crs;
    problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int r = 0; r < crs.num_rows; ++r) {
      for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
    }
    const Eigen::MatrixXd C = (J.transpose() * J).inverse();
    return C.bottomRightCorner<3, 3>();
  }
  ceres::Problem problem;
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  Eigen::Vector3d c{Eigen::Vector3d::Zero()};
  double scale{1.0};
};

TEST(MarginalCovariance, EqualsTheBlockOfTheDenseInverseWhateverTheChunking) {
  // GIVEN 60 poses (quaternion manifold + position, 360 nuisance unknowns) and a shared offset
  PoseProblem pp(60);
  const Eigen::Matrix3d dense = pp.DenseMarginal();
  // WHEN the offset's covariance is computed with the poses marginalised: by
  // default, and with one residual block per evaluation and 7 pending terms
  // (so the chunking and the sums into the sparse H are exercised)
  MarginalCovarianceOptions tiny;
  tiny.residual_blocks_per_evaluation = 1;
  tiny.pending_terms = 7;
  for (const MarginalCovarianceOptions& o : {MarginalCovarianceOptions{}, tiny}) {
    const JacobianCovariance m = MarginalCovariance(pp.problem, {pp.c.data(), &pp.scale}, o);
    // THEN it equals the dense inverse's block to rounding: 1e-10 relative
    // (measured 2.5e-14: the information has a condition number of 6.5e3, and
    // a dense inverse and a sparse LDL^T round differently)
    ASSERT_TRUE(m.ok);
    ASSERT_EQ(m.C.rows(), 3);
    EXPECT_LT((m.C - dense).norm(), 1e-10 * dense.norm());
    EXPECT_DOUBLE_EQ(m.Sigma(pp.c.data(), 2), std::sqrt(m.C(2, 2)));
    EXPECT_EQ(m.Sigma(&pp.scale, 0), 0.0);  // constant: not in the covariance
  }
}

TEST(MarginalCovariance, ReportsANuisanceThatTheDataDoNotDetermine) {
  // GIVEN the pose problem without the position priors: c + p_i is all the data see
  PoseProblem pp(5);
  std::vector<ceres::ResidualBlockId> ids;
  pp.problem.GetResidualBlocks(&ids);
  for (auto id : ids) {
    std::vector<double*> blocks;
    pp.problem.GetParameterBlocksForResidualBlock(id, &blocks);
    if (blocks.size() == 1) pp.problem.RemoveResidualBlock(id);
  }
  // THEN the marginal covariance is not ok and NaN
  const JacobianCovariance m = MarginalCovariance(pp.problem, {pp.c.data()});
  EXPECT_FALSE(m.ok);
  EXPECT_TRUE(std::isnan(m.C(0, 0)));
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
