// The per-sample and update steps must not allocate: they run at the IMU and UWB rates, as they would on
// a flight computer.
// Counts calls of the global operator new around each step.
#include <array>
#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/core/estimation/complementary_filter.h"
#include "quadsmc/core/estimation/ekf.h"
#include "quadsmc/core/estimation/imu_model.h"
#include "quadsmc/core/estimation/multilateration.h"
#include "quadsmc/core/estimation/range_kf.h"
#include "quadsmc/core/estimation/uwb_model.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements below pair malloc with free. GCC 12 at -O1 (the sanitizer
// build) inlines them into gtest's `new TestClass` and then reports a
// mismatched new/delete that is not there: silence that one warning here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace quadsmc::estimation {
namespace {

TEST(Allocation, HotPathsDoNotAllocate) {
  // Set-up may allocate (anchor lists, vectors); the steps below may not.
  const ImuModel imu;
  ImuModelState imu_state = imu.InitialState(1);
  std::vector<UwbAnchor> anchors{{0, Vec3d(0, 0, 0.2), 0.0}, {1, Vec3d(5, 0, 2.5), 0.0}, {2, Vec3d(5, 4, 0.3), 0.0},
                                 {3, Vec3d(0, 4, 2.8), 0.0}, {4, Vec3d(2, 2, 3.0), 0.0}};
  UwbSpec spec;
  spec.nlos_probability = 0.3;
  const UwbModel uwb(anchors, spec);
  UwbModelState uwb_state = uwb.InitialState(2);
  const Ekf ekf;
  EkfState x = ekf.InitialState(0.0, Vec3d(1, 1, 1), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  const ComplementaryFilter cf;
  ComplementaryFilterState cf_state;
  const RangeKf range_kf;
  RangeKfState range_state;
  std::array<UwbRange, kMaxAnchors> ranges;
  std::array<Vec3d, 5> p_WA;
  std::array<double, 5> d;
  for (int i = 0; i < 5; ++i) p_WA[static_cast<std::size_t>(i)] = anchors[static_cast<std::size_t>(i)].p_WA;
  TrueKinematics truth;
  truth.p_WB = Vec3d(1, 1, 1);

  const long before = g_allocations.load();
  for (int k = 0; k < 100; ++k) {
    const double t = 0.01 * k;
    const ImuSample s = imu.Sample(truth, t, &imu_state);
    ekf.Predict(&x, s, 0.01);
    cf.Update(&cf_state, s, 0.01);
    const int n = uwb.Sample(truth, t, &uwb_state, ranges);
    range_kf.Predict(&range_state);
    for (int i = 0; i < n; ++i) {
      const UwbRange& r = ranges[static_cast<std::size_t>(i)];
      range_kf.Update(&range_state, r.anchor_index, r.range_m);
      ekf.UpdateRange(&x, p_WA[static_cast<std::size_t>(r.anchor_index)], r.range_m, 0.0, 0.018);
      d[static_cast<std::size_t>(r.anchor_index)] = r.range_m;
    }
    const MultilaterationResult m = Multilaterate(p_WA, d);
    ekf.UpdatePosition(&x, m.p_W, m.covariance);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace quadsmc::estimation
