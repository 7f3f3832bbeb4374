// Large inputs load in linear work: a 10,000-row trajectory CSV and a
// 1,000-waypoint trajectory. The clock is never the judge (a shared machine may
// be slow); the work is counted instead, as the bytes the loader allocates, and
// doubling the input must not much more than double them. A quadratic loader
// (a dense n x n system, a copy of the rows per row) quadruples them.
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/io/scenario_io.h"
#include "tests/common/temp_root.h"

namespace {

std::atomic<std::size_t> g_allocated_bytes{0};

}  // namespace

// Counting replacements of the global allocation functions (this test binary only). They pair
// malloc with free; GCC 12 at -O1 (the sanitizer build) inlines them into gtest's `new TestClass`
// and then reports a mismatched new/delete that is not there: silence that one warning here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  g_allocated_bytes += n;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

fs::path Dir() {
  const fs::path d = test::TempRoot() / "large";  // removed when the test program ends
  fs::create_directories(d);
  return d;
}

std::string WriteCsv(int rows) {
  const fs::path p = Dir() / ("traj_" + std::to_string(rows) + ".csv");
  std::ofstream f(p);
  f << "t,x,y,z,yaw\n";
  for (int i = 0; i < rows; ++i) {
    const double t = 0.01 * i;
    f << t << "," << std::cos(0.5 * t) << "," << std::sin(0.5 * t) << "," << 1.0 + 0.01 * t << "," << 0.1 * t << "\n";
  }
  return p.string();
}

std::string WriteWaypointScenario(int points) {
  const fs::path p = Dir() / ("wp_" + std::to_string(points) + ".yaml");
  std::ofstream f(p);
  f << "trajectory:\n  type: waypoints\n  smoothness: min_snap\n  points:\n";
  for (int i = 0; i < points; ++i) {
    f << "    - {t_s: " << 0.5 * i << ", position_m: [" << std::cos(0.1 * i) << ", " << std::sin(0.1 * i)
      << ", 1], yaw_rad: 0}\n";
  }
  f << "vehicle: paper_table1\ngains: paper_smc\nduration_s: 1\n";
  return p.string();
}

template <typename Load>
std::size_t BytesAllocatedBy(Load&& load) {
  const std::size_t before = g_allocated_bytes.load();
  load();
  return g_allocated_bytes.load() - before;
}

// Doubling n: linear work gives a ratio of 2 (plus a constant part, which
// only lowers it); quadratic gives 4. 2.5 leaves room for vector growth
// (capacity doubling may land differently for n and 2n) and fails any n^2 term
// that dominates.
constexpr double kMaxRatioForDoubling = 2.5;

TEST(LargeInputs, TenThousandRowCsvLoadsInLinearWork) {
  const std::string a = WriteCsv(5000), b = WriteCsv(10000);
  const std::size_t bytes_a = BytesAllocatedBy([&] { (void)ReadTrajectoryCsv(a); });
  const std::size_t bytes_b = BytesAllocatedBy([&] { (void)ReadTrajectoryCsv(b); });
  EXPECT_GT(bytes_a, 0u);
  EXPECT_LE(static_cast<double>(bytes_b), kMaxRatioForDoubling * static_cast<double>(bytes_a))
      << bytes_a << " bytes for 5000 rows, " << bytes_b << " for 10000";
}

TEST(LargeInputs, ThousandWaypointTrajectoryLoadsInLinearWork) {
  const std::string a = WriteWaypointScenario(500), b = WriteWaypointScenario(1000);
  const std::size_t bytes_a = BytesAllocatedBy([&] { (void)ReadScenario(a); });
  const std::size_t bytes_b = BytesAllocatedBy([&] { (void)ReadScenario(b); });
  EXPECT_GT(bytes_a, 0u);
  EXPECT_LE(static_cast<double>(bytes_b), kMaxRatioForDoubling * static_cast<double>(bytes_a))
      << bytes_a << " bytes for 500 waypoints, " << bytes_b << " for 1000";
}

}  // namespace
}  // namespace quadsmc::io
