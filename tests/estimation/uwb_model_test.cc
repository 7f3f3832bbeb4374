#include "quadsmc/core/estimation/uwb_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/core/estimation/antenna_anisotropy.h"
#include "quadsmc/core/estimation/ekf.h"
#include "tests/estimation/test_util.h"

namespace quadsmc::estimation {
namespace {

using testing::ChiSquareInterval;

std::vector<UwbAnchor> FourAnchors() {
  return {{10, Vec3d(0, 0, 2), 0.05}, {11, Vec3d(0, 4, 2), -0.02}, {12, Vec3d(5, 4, 2.5), 0.0},
          {13, Vec3d(5, 0, 0.3), 0.1}};
}

TrueKinematics At(const Vec3d& p) {
  TrueKinematics k;
  k.p_WB = p;
  return k;
}

TEST(UwbModel, NoiseVarianceAndBiasReproduced) {
  // GIVEN the default variance 0.018 m^2 (eq. 38) and per-anchor biases
  UwbSpec spec;
  const UwbModel uwb(FourAnchors(), spec);
  UwbModelState st = uwb.InitialState(7);
  const TrueKinematics x = At(Vec3d(2.0, 1.5, 1.0));
  const int slots = 5000;
  std::array<double, 4> sum{}, sum2{};
  std::array<UwbRange, kMaxAnchors> out;
  for (int k = 0; k < slots; ++k) {
    const int n = uwb.Sample(x, k * 0.01, &st, out);
    ASSERT_EQ(n, 4);  // simultaneous schedule, no dropouts
    for (int i = 0; i < n; ++i) {
      const int a = out[i].anchor_index;
      const double e = out[i].range_m - uwb.TrueDistance(x, a);
      sum[a] += e;
      sum2[a] += e * e;
    }
  }
  const auto ci = ChiSquareInterval(slots - 1, 1e-3);
  for (int a = 0; a < 4; ++a) {
    const double mean = sum[a] / slots;
    const double s2 = (sum2[a] - slots * mean * mean) / (slots - 1);
    // THEN the sample variance is in the 99.9% chi-square interval and the
    // mean is the anchor's bias within 4 standard errors
    EXPECT_GT((slots - 1) * s2 / spec.noise_variance_m2, ci.lo);
    EXPECT_LT((slots - 1) * s2 / spec.noise_variance_m2, ci.hi);
    EXPECT_NEAR(mean, uwb.anchors()[a].range_bias_m, 4.0 * std::sqrt(spec.noise_variance_m2 / slots));
  }
}

TEST(UwbModel, RoundRobinCyclesAnchorsAtTheSlotRate) {
  UwbSpec spec;
  spec.schedule = UwbSchedule::kRoundRobin;
  spec.rate_hz = 40.0;
  const UwbModel uwb(FourAnchors(), spec);
  UwbModelState st = uwb.InitialState(1);
  std::array<UwbRange, kMaxAnchors> out;
  std::vector<int> order;
  // WHEN called at 1 kHz for 1 s (times from integer steps: no drift)
  for (int k = 0; k < 1000; ++k) {
    const int n = uwb.Sample(At(Vec3d(1, 1, 1)), k * 0.001, &st, out);
    ASSERT_LE(n, 1);
    if (n == 1) order.push_back(out[0].anchor_index);
  }
  // THEN 40 ranges, anchors 0, 1, 2, 3, 0, ...
  ASSERT_EQ(order.size(), 40u);
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], static_cast<int>(i % 4));
}

TEST(UwbModel, DropoutRateWithinBinomialBounds) {
  UwbSpec spec;
  spec.dropout_probability = 0.2;
  const UwbModel uwb(FourAnchors(), spec);
  UwbModelState st = uwb.InitialState(2);
  std::array<UwbRange, kMaxAnchors> out;
  const int slots = 5000;
  int received = 0;
  for (int k = 0; k < slots; ++k) received += uwb.Sample(At(Vec3d(1, 1, 1)), k * 0.01, &st, out);
  const double n = 4.0 * slots;
  // 4 sigma of a binomial(n, 0.8): p ~ 6e-5.
  EXPECT_NEAR(received / n, 0.8, 4.0 * std::sqrt(0.2 * 0.8 / n));
}

TEST(UwbModel, NlosExcessIsPositiveAndHeavyTailed) {
  // GIVEN noise-free ranges with NLOS on every range
  UwbSpec spec;
  spec.noise_variance_m2 = 0.0;
  spec.nlos_probability = 1.0;
  spec.nlos_scale_m = 0.3;
  spec.nlos_shape = 2.0;
  const UwbModel uwb(FourAnchors(), spec);
  UwbModelState st = uwb.InitialState(3);
  std::array<UwbRange, kMaxAnchors> out;
  const TrueKinematics x = At(Vec3d(2, 2, 1));
  std::vector<double> excess;
  for (int k = 0; k < 5000; ++k) {
    const int n = uwb.Sample(x, k * 0.01, &st, out);
    for (int i = 0; i < n; ++i) {
      EXPECT_TRUE(out[i].nlos);
      excess.push_back(out[i].range_m - uwb.TrueDistance(x, out[i].anchor_index) -
                       uwb.anchors()[out[i].anchor_index].range_bias_m);
    }
  }
  // THEN every excess is >= 0 (to round-off)
  EXPECT_GE(*std::min_element(excess.begin(), excess.end()), -1e-12);
  // AND the survival function matches the Lomax law P(o > x) = (1 + x/s)^-a at
  // x = median and x = 5 s (the tail: a Gaussian of the same median has ~0 there);
  // 4 binomial sigmas.
  const double N = static_cast<double>(excess.size());
  for (double xq : {0.3 * (std::sqrt(2.0) - 1.0), 1.5}) {
    const double p = std::pow(1.0 + xq / 0.3, -2.0);
    const double frac = std::count_if(excess.begin(), excess.end(), [xq](double o) { return o > xq; }) / N;
    EXPECT_NEAR(frac, p, 4.0 * std::sqrt(p * (1 - p) / N)) << xq;
  }
}

TEST(AntennaAnisotropy, HarmonicsAreOrthonormalOverTheSphere) {
  // GIVEN a Fibonacci lattice of N points, an equal-area quadrature of the sphere
  const int n = 20000;
  Eigen::Matrix<double, kAnisotropyTerms, kAnisotropyTerms> gram = Eigen::Matrix<double, 5, 5>::Zero();
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double phi = i * M_PI * (3.0 - std::sqrt(5.0));
    const Vec3d u(std::sqrt(1.0 - z * z) * std::cos(phi), std::sqrt(1.0 - z * z) * std::sin(phi), z);
    const auto f = Degree2Harmonics<double>(u);
    gram += f * f.transpose() / n;
  }
  // THEN the mean of Y2_i Y2_j is the identity (|c| is the field's RMS over all
  // directions, as the calibration file says). The lattice integrates these
  // quadratics with an error of order 1 / N (5e-5); 1e-3 leaves a margin of 20.
  EXPECT_LT((gram - Eigen::Matrix<double, 5, 5>::Identity()).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(AntennaAnisotropy, SensorAndEkfApplyTheSameFieldInTheBodyFrame) {
  // GIVEN a tag field with every coefficient, a lever arm and noise-free ranges
  UwbSpec spec;
  spec.noise_variance_m2 = 0.0;
  spec.tag_offset_B_m = Vec3d(0.05, -0.03, 0.12);
  spec.tag_anisotropy_B_m << 0.03, -0.02, 0.04, 0.01, -0.05;
  const UwbModel uwb(FourAnchors(), spec);
  EkfParams params;
  params.tag_offset_B_m = spec.tag_offset_B_m;
  params.tag_anisotropy_B_m = spec.tag_anisotropy_B_m;
  const Ekf ekf(params);
  Rng rng(21);
  double largest_field_m = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    // at random poses (any attitude)
    TrueKinematics x = At(Vec3d(2.5, 2.0, 1.0) + 0.8 * testing::RandomNormal3(&rng));
    x.R_WB = testing::RandomRotation(&rng, M_PI - 0.1);
    EkfState s;
    s.p_WB = x.p_WB;
    s.q_WB = Eigen::Quaterniond(x.R_WB);
    UwbModelState st = uwb.InitialState(3);
    std::array<UwbRange, kMaxAnchors> out;
    ASSERT_EQ(uwb.Sample(x, 0.0, &st, out), 4);
    for (int i = 0; i < 4; ++i) {
      const UwbAnchor& a = uwb.anchors()[out[i].anchor_index];
      // THEN the simulated range is distance + bias + the field at the direction
      // from the tag to the anchor in B, and the EKF predicts the same range
      // (1e-12: the same few products on metre-size values)
      const Vec3d p_WT = x.p_WB + x.R_WB * spec.tag_offset_B_m;
      const Vec3d u_B = x.R_WB.transpose() * (a.p_WA - p_WT).normalized();
      const double field_m = spec.tag_anisotropy_B_m.dot(Degree2Harmonics<double>(u_B));
      largest_field_m = std::max(largest_field_m, std::abs(field_m));
      EXPECT_NEAR(out[i].range_m, (p_WT - a.p_WA).norm() + a.range_bias_m + field_m, 1e-12);
      EXPECT_NEAR(ekf.PredictRange(s, a.p_WA, a.range_bias_m, nullptr), out[i].range_m, 1e-12);
    }
  }
  // and the field was not negligible at these poses (it is ~7 cm RMS)
  EXPECT_GT(largest_field_m, 0.03);
}

TEST(UwbModel, LeverArmRotatesWithTheBody) {
  UwbSpec spec;
  spec.noise_variance_m2 = 0.0;
  spec.tag_offset_B_m = Vec3d(0.1, 0.0, 0.05);
  const UwbModel uwb(FourAnchors(), spec);
  UwbModelState st = uwb.InitialState(4);
  TrueKinematics x = At(Vec3d(1, 2, 1));
  x.R_WB = RotZ(M_PI / 2);  // tag now at p + (0, 0.1, 0.05)
  std::array<UwbRange, kMaxAnchors> out;
  const int n = uwb.Sample(x, 0.0, &st, out);
  ASSERT_EQ(n, 4);
  for (int i = 0; i < n; ++i) {
    const UwbAnchor& a = uwb.anchors()[out[i].anchor_index];
    const double expected = (Vec3d(1, 2.1, 1.05) - a.p_WA).norm() + a.range_bias_m;
    EXPECT_NEAR(out[i].range_m, expected, 1e-12);
    EXPECT_EQ(out[i].anchor_id, a.id);
  }
}

TEST(UwbModel, RejectsBadConfiguration) {
  EXPECT_THROW(UwbModel({}, UwbSpec{}), std::invalid_argument);
  UwbSpec bad;
  bad.dropout_probability = 1.5;
  EXPECT_THROW(UwbModel(FourAnchors(), bad), std::invalid_argument);
}

}  // namespace
}  // namespace quadsmc::estimation
