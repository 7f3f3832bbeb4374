// Every analytic Jacobian of the EKF against central finite differences on
// the manifold: (f(x (+) h e_i) (-) f(x) - (f(x (+) -h e_i) (-) f(x))) / 2h.
#include <gtest/gtest.h>

#include "quadsmc/core/estimation/ekf.h"
#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

using testing::RandomNormal3;
using testing::RandomRotation;

// Central differences with h = 1e-6 have truncation error ~h^2 |f'''| ~ 1e-12
// and round-off ~eps |f| / h ~ 1e-10 for |f| ~ 1 (positions of a few metres):
// 1e-7 leaves a margin of 1000 and is still 1e-6 of the entries (~0.1..1).
constexpr double kH = 1e-6;
constexpr double kTol = 1e-7;

EkfState RandomState(Rng* rng) {
  EkfState x;
  x.p_WB = 3.0 * RandomNormal3(rng);
  x.v_WB_W = RandomNormal3(rng);
  x.q_WB = Eigen::Quaterniond(RandomRotation(rng, M_PI - 0.1));
  x.b_a = 0.2 * RandomNormal3(rng);
  x.b_g = 0.05 * RandomNormal3(rng);
  x.P = ErrorCov::Identity();
  return x;
}

ImuSample RandomImu(Rng* rng) {
  ImuSample s;
  s.gyro_B = 2.0 * RandomNormal3(rng);  // rad/s: aggressive so that Exp(wT) != I matters
  s.accel_B = Vec3d(0.0, 0.0, 9.81) + 3.0 * RandomNormal3(rng);
  return s;
}

EkfParams ParamsWithLeverArm() {
  EkfParams p;
  p.tag_offset_B_m = Vec3d(0.05, -0.03, 0.12);
  return p;
}

TEST(EkfJacobian, TransitionMatchesFiniteDifferences) {
  // GIVEN random states, IMU samples and steps up to 20 ms
  const Ekf ekf;
  Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const EkfState x = RandomState(&rng);
    const ImuSample imu = RandomImu(&rng);
    const double dt = 0.001 + 0.019 * rng.Uniform();
    const ErrorCov F = ekf.TransitionJacobian(x, imu, dt);
    EkfState fx = x;
    ekf.PropagateNominal(&fx, imu, dt);
    ErrorCov F_num;
    for (int i = 0; i < kErrorStateDim; ++i) {
      EkfState xp = x;
      EkfState xm = x;
      Ekf::Inject(ErrorVec::Unit(i) * kH, &xp);
      Ekf::Inject(-ErrorVec::Unit(i) * kH, &xm);
      ekf.PropagateNominal(&xp, imu, dt);
      ekf.PropagateNominal(&xm, imu, dt);
      F_num.col(i) = (Ekf::Difference(xp, fx) - Ekf::Difference(xm, fx)) / (2.0 * kH);
    }
    // THEN the analytic F agrees entry by entry
    EXPECT_LT((F - F_num).cwiseAbs().maxCoeff(), kTol) << "trial " << trial << "\n" << F - F_num;
  }
}

TEST(EkfJacobian, NoiseInputMatchesFiniteDifferences) {
  // GIVEN the noise entering as a_m - n_a, g_m - n_g and bias increments
  const Ekf ekf;
  Rng rng(12);
  for (int trial = 0; trial < 100; ++trial) {
    const EkfState x = RandomState(&rng);
    const ImuSample imu = RandomImu(&rng);
    const double dt = 0.001 + 0.019 * rng.Uniform();
    auto propagate = [&](const Eigen::Matrix<double, 12, 1>& n) {
      EkfState y = x;
      ImuSample noisy = imu;
      noisy.accel_B -= n.segment<3>(0);
      noisy.gyro_B -= n.segment<3>(3);
      ekf.PropagateNominal(&y, noisy, dt);
      y.b_a += n.segment<3>(6);
      y.b_g += n.segment<3>(9);
      return y;
    };
    const EkfState f0 = propagate(Eigen::Matrix<double, 12, 1>::Zero());
    NoiseJacobian G_num;
    for (int i = 0; i < 12; ++i) {
      const Eigen::Matrix<double, 12, 1> e = Eigen::Matrix<double, 12, 1>::Unit(i) * kH;
      G_num.col(i) = (Ekf::Difference(propagate(e), f0) - Ekf::Difference(propagate(-e), f0)) / (2.0 * kH);
    }
    const NoiseJacobian G = ekf.NoiseInputJacobian(x, imu, dt);
    EXPECT_LT((G - G_num).cwiseAbs().maxCoeff(), kTol) << "trial " << trial;

    // AND the block-wise Q_d equals G diag(cov n) G^T (to round-off of entries ~1e-6)
    const EkfParams& p = ekf.params();
    Eigen::Matrix<double, 12, 1> cov_n;
    cov_n << Vec3d::Constant(p.accel_noise_density * p.accel_noise_density * p.imu_rate_hz),
        Vec3d::Constant(p.gyro_noise_density * p.gyro_noise_density * p.imu_rate_hz),
        Vec3d::Constant(p.accel_bias_random_walk * p.accel_bias_random_walk * dt),
        Vec3d::Constant(p.gyro_bias_random_walk * p.gyro_bias_random_walk * dt);
    const ErrorCov Q_ref = G * cov_n.asDiagonal() * G.transpose();
    EXPECT_LT((ekf.DiscreteProcessNoise(x, imu, dt) - Q_ref).cwiseAbs().maxCoeff(), 1e-18);
  }
}

TEST(EkfJacobian, PositionMeasurementMatchesFiniteDifferences) {
  const Ekf ekf(ParamsWithLeverArm());
  Rng rng(13);
  for (int trial = 0; trial < 200; ++trial) {
    const EkfState x = RandomState(&rng);
    PositionJacobian H;
    ekf.PredictTagPosition(x, &H);
    PositionJacobian H_num;
    for (int i = 0; i < kErrorStateDim; ++i) {
      EkfState xp = x;
      EkfState xm = x;
      Ekf::Inject(ErrorVec::Unit(i) * kH, &xp);
      Ekf::Inject(-ErrorVec::Unit(i) * kH, &xm);
      H_num.col(i) = (ekf.PredictTagPosition(xp, nullptr) - ekf.PredictTagPosition(xm, nullptr)) / (2.0 * kH);
    }
    EXPECT_LT((H - H_num).cwiseAbs().maxCoeff(), kTol) << "trial " << trial;
  }
}

TEST(EkfJacobian, RangeMeasurementMatchesFiniteDifferences) {
  const Ekf ekf(ParamsWithLeverArm());
  Rng rng(14);
  for (int trial = 0; trial < 200; ++trial) {
    const EkfState x = RandomState(&rng);
    // Anchors at least ~0.5 m away: the range is smooth there (curvature 1/rho).
    const Vec3d p_WA = x.p_WB + (0.5 + 5.0 * rng.Uniform()) * RandomNormal3(&rng).normalized();
    RangeJacobian H;
    ekf.PredictRange(x, p_WA, 0.1, &H);
    RangeJacobian H_num;
    for (int i = 0; i < kErrorStateDim; ++i) {
      EkfState xp = x;
      EkfState xm = x;
      Ekf::Inject(ErrorVec::Unit(i) * kH, &xp);
      Ekf::Inject(-ErrorVec::Unit(i) * kH, &xm);
      H_num(i) = (ekf.PredictRange(xp, p_WA, 0.1, nullptr) - ekf.PredictRange(xm, p_WA, 0.1, nullptr)) / (2.0 * kH);
    }
    EXPECT_LT((H - H_num).cwiseAbs().maxCoeff(), kTol) << "trial " << trial;
  }
}

TEST(EkfJacobian, InjectAndDifferenceAreInverse) {
  Rng rng(15);
  for (int trial = 0; trial < 100; ++trial) {
    const EkfState x = RandomState(&rng);
    ErrorVec dx;
    for (int i = 0; i < kErrorStateDim; ++i) dx(i) = rng.Normal();
    dx.segment<3>(kIdxTheta) *= 0.5;  // |dtheta| < pi for the principal log
    EkfState y = x;
    Ekf::Inject(dx, &y);
    // 1e-12: a few 3x3 products and one log on unit-size data.
    EXPECT_LT((Ekf::Difference(y, x) - dx).norm(), 1e-12);
    EXPECT_NEAR(y.q_WB.norm(), 1.0, 1e-15);
  }
}

}  // namespace
}  // namespace quadsmc::estimation
