#include "quadsmc/core/estimation/imu_model.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

using testing::ChiSquareInterval;

constexpr double kDeg = M_PI / 180.0;

TrueKinematics Level() { return TrueKinematics{}; }

TEST(ImuModel, DefaultsAreTable5) {
  const ImuSpec s;
  EXPECT_DOUBLE_EQ(s.gyro.full_scale, 1000.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.gyro.lsb, 0.030 * kDeg);
  EXPECT_DOUBLE_EQ(s.accel.full_scale, 8.0 * 9.80665);
  EXPECT_DOUBLE_EQ(s.accel.lsb, 0.2e-3 * 9.80665);
}

TEST(ImuModel, NoiseFreeLevelImuReadsPlusG) {
  // GIVEN no noise, no bias; WHEN level at rest THEN a_m = +g e3 (docs/estimation.md, IMU model)
  ImuSpec spec;
  spec.gyro.noise_density = spec.accel.noise_density = 0.0;
  spec.gyro.bias_random_walk = spec.accel.bias_random_walk = 0.0;
  const ImuModel imu(spec);
  ImuModelState st = imu.InitialState(1, Vec3d::Zero(), Vec3d::Zero());
  const ImuSample s = imu.Sample(Level(), 0.0, &st);
  // Within half an LSB of quantisation.
  EXPECT_NEAR(s.accel_B.z(), 9.81, 0.5 * spec.accel.lsb);
  EXPECT_NEAR(s.accel_B.head<2>().norm(), 0.0, 1e-12);
  // AND a body rolled by 90 deg about x reads g along +y_B (R^T e3 = (0, 1, 0))
  TrueKinematics rolled;
  rolled.R_WB = RotX(M_PI / 2);
  const ImuSample r = imu.Sample(rolled, 0.001, &st);
  EXPECT_NEAR(r.accel_B.y(), 9.81, 0.5 * spec.accel.lsb);
}

TEST(ImuModel, WhiteNoiseVarianceWithinChiSquareInterval) {
  // GIVEN the default spec at 1 kHz without bias drift, n = 20000 samples at rest
  ImuSpec spec;
  spec.gyro.bias_random_walk = spec.accel.bias_random_walk = 0.0;
  const ImuModel imu(spec);
  const Vec3d b_g(0.01, -0.02, 0.005);
  const Vec3d b_a(0.1, 0.0, -0.05);
  ImuModelState st = imu.InitialState(42, b_g, b_a);
  const int n = 20000;
  Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> sum2 = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> truth;
  truth << b_g, Vec3d(0, 0, 9.81) + b_a;
  for (int k = 0; k < n; ++k) {
    const ImuSample s = imu.Sample(Level(), k * imu.period(), &st);
    Eigen::Matrix<double, 6, 1> e;
    e << s.gyro_B, s.accel_B;
    e -= truth;
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  // THEN (n-1) s^2 / sigma^2 lies in the 99.9% chi2(n-1) interval per axis,
  // with sigma^2 = density^2 * rate + lsb^2 / 12 (quantisation of a signal
  // whose noise spans many LSBs is uniform; Sheppard's correction).
  const auto ci = ChiSquareInterval(n - 1, 1e-3);
  for (int i = 0; i < 6; ++i) {
    const ImuAxisSpec& ax = i < 3 ? spec.gyro : spec.accel;
    const double var = (i < 3 ? imu.GyroSampleSigma() * imu.GyroSampleSigma()
                              : imu.AccelSampleSigma() * imu.AccelSampleSigma()) +
                       ax.lsb * ax.lsb / 12.0;
    const double mean = sum(i) / n;
    const double s2 = (sum2(i) - n * mean * mean) / (n - 1);
    const double stat = (n - 1) * s2 / var;
    EXPECT_GT(stat, ci.lo) << "axis " << i;
    EXPECT_LT(stat, ci.hi) << "axis " << i;
    // AND the mean is the bias: |mean| < 4 sigma / sqrt(n) (p ~ 6e-5 per axis)
    EXPECT_LT(std::abs(mean), 4.0 * std::sqrt(var / n)) << "axis " << i;
  }
}

TEST(ImuModel, BiasRandomWalkVarianceGrowsLinearly) {
  // GIVEN 300 seeded IMUs with zero white noise, WHEN sampled for T = 4 s at
  // 1 kHz, THEN b(T) - b(0) ~ N(0, sigma_wb^2 T) (eq. 41): the pooled
  // sum of squares over 3 axes x 300 runs is chi2(900) after scaling.
  ImuSpec spec;
  spec.gyro.noise_density = spec.accel.noise_density = 0.0;
  spec.gyro.lsb = spec.accel.lsb = 0.0;
  const ImuModel imu(spec);
  const int runs = 300;
  const double T = 4.0;
  double ss_g = 0.0;
  double ss_a = 0.0;
  for (int r = 0; r < runs; ++r) {
    ImuModelState st = imu.InitialState(1000 + r, Vec3d::Zero(), Vec3d::Zero());
    ImuSample s;
    for (int k = 0; k <= static_cast<int>(T * spec.rate_hz); ++k) s = imu.Sample(Level(), k * imu.period(), &st);
    ss_g += st.b_g.squaredNorm();
    ss_a += st.b_a.squaredNorm();
  }
  const auto ci = ChiSquareInterval(3 * runs, 1e-3);
  const double vg = spec.gyro.bias_random_walk * spec.gyro.bias_random_walk * T;
  const double va = spec.accel.bias_random_walk * spec.accel.bias_random_walk * T;
  EXPECT_GT(ss_g / vg, ci.lo);
  EXPECT_LT(ss_g / vg, ci.hi);
  EXPECT_GT(ss_a / va, ci.lo);
  EXPECT_LT(ss_a / va, ci.hi);
}

TEST(ImuModel, InitialBiasDrawnWithSpecSigma) {
  const ImuModel imu;
  const int runs = 500;
  double ss = 0.0;
  for (int r = 0; r < runs; ++r) ss += imu.InitialState(r).b_g.squaredNorm();
  const auto ci = ChiSquareInterval(3 * runs, 1e-3);
  const double v = imu.spec().gyro.initial_bias_sigma * imu.spec().gyro.initial_bias_sigma;
  EXPECT_GT(ss / v, ci.lo);
  EXPECT_LT(ss / v, ci.hi);
}

TEST(ImuModel, ClipsAtFullScaleAndQuantisesToLsb) {
  const ImuModel imu;
  const ImuSpec& spec = imu.spec();
  ImuModelState st = imu.InitialState(3, Vec3d::Zero(), Vec3d::Zero());
  // GIVEN a 2000 deg/s spin about z and a 12 g push along x
  TrueKinematics k;
  k.w_WB_B = Vec3d(0.0, 0.0, 2000.0 * kDeg);
  k.a_WB_W = Vec3d(12.0 * 9.80665, 0.0, 0.0);
  const ImuSample s = imu.Sample(k, 0.0, &st);
  // THEN both clip to the largest representable output, and flag it
  EXPECT_TRUE(s.gyro_clipped);
  EXPECT_TRUE(s.accel_clipped);
  EXPECT_DOUBLE_EQ(s.gyro_B.z(), std::floor(spec.gyro.full_scale / spec.gyro.lsb) * spec.gyro.lsb);
  EXPECT_DOUBLE_EQ(s.accel_B.x(), std::floor(spec.accel.full_scale / spec.accel.lsb) * spec.accel.lsb);
  EXPECT_LE(s.gyro_B.z(), spec.gyro.full_scale);
  // AND every output is an integer number of LSBs (to 1e-9 LSB of round-off)
  for (int n = 0; n < 1000; ++n) {
    TrueKinematics m;
    m.w_WB_B = Vec3d(std::sin(n), std::cos(n), 0.1 * n * kDeg);
    const ImuSample q = imu.Sample(m, 0.001 * (n + 1), &st);
    EXPECT_FALSE(q.gyro_clipped);
    for (int i = 0; i < 3; ++i) {
      const double counts = q.gyro_B(i) / spec.gyro.lsb;
      EXPECT_NEAR(counts, std::round(counts), 1e-9);
      const double acounts = q.accel_B(i) / spec.accel.lsb;
      EXPECT_NEAR(acounts, std::round(acounts), 1e-9);
    }
  }
}

TEST(ImuModel, QuantisationErrorIsAtMostHalfLsb) {
  ImuAxisSpec ax{.full_scale = 10.0, .lsb = 0.01, .noise_density = 0, .bias_random_walk = 0, .initial_bias_sigma = 0};
  Rng rng(5);
  for (int n = 0; n < 10000; ++n) {
    const Vec3d v = testing::RandomUniform3(&rng, -9.99, 9.99);
    Vec3d q = v;
    EXPECT_FALSE(ImuModel::QuantiseAndClip(ax, &q));
    EXPECT_LE((q - v).cwiseAbs().maxCoeff(), 0.5 * ax.lsb + 1e-15);
  }
}

TEST(ImuModel, SameSeedSameSamples) {
  const ImuModel imu;
  ImuModelState a = imu.InitialState(9);
  ImuModelState b = imu.InitialState(9);
  ImuModelState c = imu.InitialState(10);
  bool any_diff = false;
  for (int k = 0; k < 100; ++k) {
    const ImuSample sa = imu.Sample(Level(), k * 0.001, &a);
    const ImuSample sb = imu.Sample(Level(), k * 0.001, &b);
    const ImuSample sc = imu.Sample(Level(), k * 0.001, &c);
    EXPECT_EQ(sa.gyro_B, sb.gyro_B);
    EXPECT_EQ(sa.accel_B, sb.accel_B);
    any_diff = any_diff || sa.gyro_B != sc.gyro_B;
  }
  EXPECT_TRUE(any_diff);
}

}  // namespace
}  // namespace quadsmc::estimation
