// The online metrics accumulator (quadsmc/core/metrics.h): its one-pass indices
// against a two-pass computation over the stored samples, and the option that
// skips the position errors' distribution without touching anything else.
#include "quadsmc/core/metrics.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"
#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

struct Sample {
  double t;
  Vec3d e_p, e_R;
  Vec4d u;
  bool saturated;
  double cos_tilt;
};

// A decaying oscillation plus seeded noise: crosses zero, settles, has a tail.
std::vector<Sample> Samples(double dt, int n, unsigned seed) {
  estimation::Rng rng(seed);
  const auto noise = [&rng] { return test::NormalWith(rng, 0.01); };
  std::vector<Sample> s;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    Sample x;
    x.t = t;
    for (int i = 0; i < 3; ++i) {
      x.e_p[i] = (0.5 + 0.2 * i) * std::exp(-t) * std::cos((2.0 + i) * t) + noise();
      x.e_R[i] = 0.1 * std::exp(-2.0 * t) * std::sin((1.0 + i) * t) + 0.1 * noise();
    }
    x.u[0] = 10.0 + noise();
    x.u[1] = noise();
    x.u[2] = noise();
    x.u[3] = 0.1 * noise();
    x.saturated = k % 7 == 0;
    x.cos_tilt = std::cos(0.3 * std::exp(-t));
    s.push_back(x);
  }
  return s;
}

RunMetrics Accumulate(const std::vector<Sample>& samples, double dt, double duration, bool distribution) {
  MetricsAccumulator acc(dt, duration, MetricSettings{}, distribution);
  for (const Sample& x : samples) acc.Add(x.t, x.e_p, x.e_R, x.u, x.saturated, x.cos_tilt);
  return acc.Finish();
}

TEST(Metrics, OnePassDistributionMatchesTwoPass) {
  // GIVEN 5 s of samples at 1 kHz
  constexpr double kDt = 1e-3;
  constexpr int kN = 5000;
  const std::vector<Sample> samples = Samples(kDt, kN, 11);
  // WHEN accumulated online
  const RunMetrics m = Accumulate(samples, kDt, kN * kDt, true);
  // THEN min, max, share within the band and the standard deviation equal a
  // two-pass computation: min/max/share exactly, the deviation to 1e-12
  // relative (Welford against mean-then-squares, both O(n eps) in rounding).
  constexpr double kWelfordTol = 1e-12;
  for (int i = 0; i < 3; ++i) {
    double lo = samples[0].e_p[i], hi = lo, sum = 0.0;
    long within = 0;
    for (const Sample& x : samples) {
      lo = std::min(lo, x.e_p[i]);
      hi = std::max(hi, x.e_p[i]);
      sum += x.e_p[i];
      if (std::abs(x.e_p[i]) <= MetricSettings{}.within_band_m) ++within;
    }
    const double mean = sum / kN;
    double sq = 0.0;
    for (const Sample& x : samples) sq += (x.e_p[i] - mean) * (x.e_p[i] - mean);
    const ErrorIndices& e = m.position[i];
    EXPECT_EQ(e.min, lo);
    EXPECT_EQ(e.max, hi);
    EXPECT_EQ(e.share_within_band, static_cast<double>(within) / kN);
    EXPECT_NEAR(e.std_dev, std::sqrt(sq / kN), kWelfordTol * std::sqrt(sq / kN));
  }
}

void ExpectSameExceptDistribution(const RunMetrics& all, const RunMetrics& cost) {
  for (int i = 0; i < 3; ++i) {
    const ErrorIndices& a = all.position[i];
    const ErrorIndices& c = cost.position[i];
    EXPECT_EQ(c.iae, a.iae);
    EXPECT_EQ(c.ise, a.ise);
    EXPECT_EQ(c.mae, a.mae);
    EXPECT_EQ(c.rms_last_half, a.rms_last_half);
    EXPECT_EQ(c.overshoot, a.overshoot);
    if (std::isnan(a.settling_time_s)) {
      EXPECT_TRUE(std::isnan(c.settling_time_s));
    } else {
      EXPECT_EQ(c.settling_time_s, a.settling_time_s);
    }
    EXPECT_TRUE(std::isnan(c.min) && std::isnan(c.max) && std::isnan(c.share_within_band) && std::isnan(c.std_dev));
    EXPECT_EQ(cost.attitude[i].iae, all.attitude[i].iae);
    EXPECT_EQ(cost.attitude[i].ise, all.attitude[i].ise);
  }
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(cost.inputs[j].isci, all.inputs[j].isci);
    EXPECT_EQ(cost.inputs[j].max_abs, all.inputs[j].max_abs);
    EXPECT_EQ(cost.inputs[j].chattering, all.inputs[j].chattering);
  }
  EXPECT_EQ(cost.attitude_error_rms_last_half, all.attitude_error_rms_last_half);
  EXPECT_EQ(cost.max_tilt_rad, all.max_tilt_rad);
  EXPECT_EQ(cost.motor_saturation_share, all.motor_saturation_share);
  EXPECT_EQ(cost.duration_s, all.duration_s);
}

TEST(Metrics, SkippingTheDistributionLeavesEveryOtherIndexBitIdentical) {
  // GIVEN the same samples, accumulated with and without the distribution
  const std::vector<Sample> samples = Samples(1e-3, 3000, 5);
  const RunMetrics all = Accumulate(samples, 1e-3, 3.0, true);
  const RunMetrics cost = Accumulate(samples, 1e-3, 3.0, false);
  // THEN the skipped indices read NaN and all others are the same bits
  ExpectSameExceptDistribution(all, cost);
}

TEST(Metrics, ClosedLoopRunWithoutTheDistributionIsTheSameRun) {
  // GIVEN the paper's helix, simulated with all metrics and with the subset
  Scenario s;
  s.vehicle = test::PaperVehicle();
  s.trajectory = PaperHelix();
  s.duration_s = 5.0;
  SimulationOptions subset;
  subset.error_distribution_metrics = false;
  const SimulationResult all = Simulate(s);
  const SimulationResult cost = Simulate(s, subset);
  // THEN the flight itself is unchanged and so is every index a cost reads
  EXPECT_EQ(cost.final_state.p_WB, all.final_state.p_WB);
  EXPECT_EQ(cost.diverged, all.diverged);
  ExpectSameExceptDistribution(all.metrics, cost.metrics);
}

}  // namespace
}  // namespace quadsmc
