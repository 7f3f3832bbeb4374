// Flight self-calibration of a log longer than one window (FlightOptions::window_s): solved
// window by window, each with the calibration posterior of the windows before it as its prior,
// it must give the answer of the one joint problem within a fraction of its sigmas, with the
// same sigmas, in the memory of one window. Memory is judged by the heap bytes held at the
// peak (tests/common/heap_peak.h), never by the clock; this binary replaces the global
// allocation functions for that.
#include <cmath>
#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/calibration/flight_calibration.h"
#include "tests/common/heap_peak.h"
#include "tests/common/synthetic_log.h"

namespace quadsmc::calibration {
namespace {

struct Runs {
  SyntheticSurveyOptions o;
  SyntheticSurveyLog syn;
  FlightOutput joint, windowed;
  std::size_t joint_heap{}, windowed_heap{};
};

// A 100 s synthetic flight (turning yaw, 8 anchors, 3 % NLOS, a common range bias of 0.1 m),
// calibrated as one problem and with window_s 34 s: three windows of about 33 s (at least 150
// keyframes each, the fewest a window may have). With `bias` kPerAnchor the anchors' biases
// differ (drawn with a sigma of 0.1 m) and the flight estimates one per anchor.
Runs CalibrateBothWays(BiasModel bias = BiasModel::kShared) {
  Runs r;
  r.o.seed = 5;
  r.o.duration = 100.0;
  r.o.bias_sigma = bias == BiasModel::kPerAnchor ? 0.1 : 0.0;
  r.syn = MakeSurveyLog(r.o);
  io::FlightLog log = r.syn.log;
  log.truth.reset();
  if (bias == BiasModel::kShared) {
    for (auto& u : log.uwb) u.range_m += 0.1;
  }
  FlightOptions fo;
  fo.bias = bias;
  fo.gyro_noise_density_radps_per_sqrthz = r.o.gyro_noise_radps / std::sqrt(r.o.imu_rate_hz);
  fo.accel_noise_density_mps2_per_sqrthz = r.o.accel_noise_mps2 / std::sqrt(r.o.imu_rate_hz);
  fo.window_s = 0.0;
  r.joint_heap = test::PeakHeapBytesOf([&] { r.joint = RunFlightCalibration(log, fo); });
  fo.window_s = 34.0;
  r.windowed_heap = test::PeakHeapBytesOf([&] { r.windowed = RunFlightCalibration(log, fo); });
  return r;
}

// The windows cut the log into equal parts in time order and use every range and keyframe once.
void ExpectWindowsPartitionTheLog(const Runs& r) {
  ASSERT_EQ(r.joint.diagnostics.windows.size(), 1u);
  ASSERT_EQ(r.windowed.diagnostics.windows.size(), 3u);
  const auto& w = r.windowed.diagnostics.windows;
  // Neighbours share their boundary keyframe; the windows hold equal counts of keyframe
  // intervals to one (0.2 s).
  for (std::size_t i = 0; i + 1 < w.size(); ++i) EXPECT_EQ(w[i].t1_s, w[i + 1].t0_s) << i;
  for (const FlightWindow& fw : w) EXPECT_NEAR(fw.t1_s - fw.t0_s, w[0].t1_s - w[0].t0_s, 0.2 + 1e-9);
  // Every range is used once, and every keyframe (the boundary ones once).
  EXPECT_EQ(r.windowed.diagnostics.n_ranges_used, r.joint.diagnostics.n_ranges_used);
  EXPECT_EQ(r.windowed.diagnostics.n_keyframes, r.joint.diagnostics.n_keyframes);
  EXPECT_NE(r.windowed.result.report_markdown.find("## Windows"), std::string::npos);
}

// The windowed result is the joint one within `within` of its sigmas.
void ExpectTheJointAnswer(const Runs& r, double within) {
  // The windows see the same data and the same factors; a window hands its calibration unknowns
  // and its last keyframe on with their marginal information, so in a linear problem the result
  // would be the joint one exactly. What differs: the earlier windows' information is taken at
  // their own estimate (a linearisation of a nearly linear problem), each window estimates its own
  // range sigma, and the autocorrelation times come from the same residual series. Measured with
  // the shared bias: the estimates differ by at most 0.12 sigma (anchors, IMU biases, range
  // bias), the sigmas by at most 2.3 % (1.0 % with white residuals); with a bias per anchor, 0.28
  // sigma and 4 %. The bounds leave room for another machine's rounding; a window that lost its
  // prior or its boundary keyframe fails them (an earlier version that started each window on a
  // trajectory of its own: up to 1.2 sigma and 18 %, measured).
  for (std::size_t a = 0; a < r.joint.result.anchors.size(); ++a) {
    const AnchorEstimate& j = r.joint.result.anchors[a];
    const AnchorEstimate& w = r.windowed.result.anchors[a];
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(w.p_WA[k], j.p_WA[k], within * j.position_sigma_m[k]) << "anchor " << j.id << " axis " << k;
      EXPECT_NEAR(w.position_sigma_m[k], j.position_sigma_m[k], 0.05 * j.position_sigma_m[k])
          << "anchor " << j.id << " axis " << k;
    }
  }
  for (std::size_t a = 0; a < r.joint.result.anchors.size(); ++a) {  // one bias shared, or one each
    const AnchorEstimate& j = r.joint.result.anchors[a];
    const AnchorEstimate& w = r.windowed.result.anchors[a];
    ASSERT_TRUE(j.range_bias_m && w.range_bias_m);
    EXPECT_NEAR(*w.range_bias_m, *j.range_bias_m, within * j.range_bias_sigma_m) << "anchor " << j.id;
  }
  const ImuEstimate& ji = *r.joint.result.imu;
  const ImuEstimate& wi = *r.windowed.result.imu;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR((*wi.accel_bias_B_mps2)[k], (*ji.accel_bias_B_mps2)[k], within * ji.accel_bias_sigma_mps2[k]) << k;
    EXPECT_NEAR((*wi.gyro_bias_B_radps)[k], (*ji.gyro_bias_B_radps)[k], within * ji.gyro_bias_sigma_radps[k]) << k;
  }
}

// The windowed run holds the memory of one window.
void ExpectTheMemoryOfOneWindow(const Runs& r) {
  // The problem's memory (Ceres's Jacobian rows, the range groups, the range list) grows with the
  // ranges it holds; a window holds a third of them. The log (the same in both runs) and the
  // per-range residuals kept for the statistics (16 B a range) are outside the problem, so the
  // whole falls by less than 3x: measured 0.49 of the joint peak (16.3 of 33.2 MB).
  EXPECT_LT(static_cast<double>(r.windowed_heap), 0.6 * static_cast<double>(r.joint_heap))
      << r.windowed_heap << " B windowed, " << r.joint_heap << " B joint";
}

// One test for the three checks: each calibrates the same log twice, which under the sanitizers
// costs about 20 s a time.
TEST(FlightWindows, ALongLogInWindowsGivesTheJointAnswerInTheMemoryOfOneWindow) {
  const Runs r = CalibrateBothWays();
  {
    SCOPED_TRACE("the windows partition the log");
    ExpectWindowsPartitionTheLog(r);
  }
  {
    SCOPED_TRACE("the joint answer");
    ExpectTheJointAnswer(r, 0.25);
  }
  {
    SCOPED_TRACE("the memory of one window");
    ExpectTheMemoryOfOneWindow(r);
  }
}

// The same with a bias per anchor (forced; the flight does not choose it): each anchor's bias is
// carried from window to window with its information like the shared one. The bound is wider
// (0.4 sigma, measured 0.28): an anchor's bias and its distance along its mean line of sight are
// correlated near 1 in this model, so the linearised prior of a window carries that pair less
// exactly than the shared bias, which every anchor's ranges see.
TEST(FlightWindows, PerAnchorBiasesInWindowsGiveTheJointAnswer) {
  const Runs r = CalibrateBothWays(BiasModel::kPerAnchor);
  ExpectWindowsPartitionTheLog(r);
  ExpectTheJointAnswer(r, 0.4);
}

}  // namespace
}  // namespace quadsmc::calibration
