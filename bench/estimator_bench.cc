// Google Benchmark of the estimation hot paths ("a predict step
// should cost well under 10 microseconds"). Inputs vary per iteration so that
// the compiler cannot hoist the work.
#include <array>
#include <vector>

#include <benchmark/benchmark.h>

#include "quadsmc/core/estimation/complementary_filter.h"
#include "quadsmc/core/estimation/ekf.h"
#include "quadsmc/core/estimation/imu_model.h"
#include "quadsmc/core/estimation/multilateration.h"
#include "quadsmc/core/estimation/uwb_model.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"

namespace quadsmc::estimation {
namespace {

ImuSample Imu(int k) {
  ImuSample s;
  s.gyro_B = Vec3d(0.1 * std::sin(0.01 * k), 0.2, -0.05);
  s.accel_B = Vec3d(0.3, -0.1, 9.81 + 0.01 * std::cos(0.01 * k));
  return s;
}

void BM_EkfPredict(benchmark::State& state) {
  const Ekf ekf;
  EkfState x = ekf.InitialState(0.0, Vec3d(1, 2, 1), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  int k = 0;
  for (auto _ : state) {
    ekf.Predict(&x, Imu(k++), 1e-3);
    benchmark::DoNotOptimize(x.P(0, 0));
    if ((k & 1023) == 0) x = ekf.InitialState(0.0, Vec3d(1, 2, 1), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  }
}
BENCHMARK(BM_EkfPredict);

void BM_EkfUpdatePosition(benchmark::State& state) {
  const Ekf ekf;
  const EkfState x0 = ekf.InitialState(0.0, Vec3d(1, 2, 1), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  EkfState x = x0;
  const Mat3d R = 0.01 * Mat3d::Identity();
  int k = 0;
  for (auto _ : state) {
    ekf.UpdatePosition(&x, Vec3d(1.0 + 0.001 * (k & 7), 2.0, 1.0), R);
    benchmark::DoNotOptimize(x.P(0, 0));
    if ((++k & 255) == 0) x = x0;
  }
}
BENCHMARK(BM_EkfUpdatePosition);

void BM_EkfUpdateRange(benchmark::State& state) {
  const Ekf ekf;
  const EkfState x0 = ekf.InitialState(0.0, Vec3d(1, 2, 1), Vec3d::Zero(), Eigen::Quaterniond::Identity());
  EkfState x = x0;
  const std::array<Vec3d, 4> anchors{Vec3d(0, 0, 2), Vec3d(5, 0, 2.5), Vec3d(5, 4, 0.3), Vec3d(0, 4, 2.8)};
  int k = 0;
  for (auto _ : state) {
    const Vec3d& a = anchors[static_cast<std::size_t>(k & 3)];
    ekf.UpdateRange(&x, a, (Vec3d(1, 2, 1) - a).norm() + 0.01, 0.0, 0.018);
    benchmark::DoNotOptimize(x.P(0, 0));
    if ((++k & 255) == 0) x = x0;
  }
}
BENCHMARK(BM_EkfUpdateRange);

void BM_ComplementaryFilterStep(benchmark::State& state) {
  const ComplementaryFilter cf;
  ComplementaryFilterState s;
  int k = 0;
  for (auto _ : state) {
    cf.Update(&s, Imu(k++), 1e-3);
    benchmark::DoNotOptimize(s.q_WB.w());
  }
}
BENCHMARK(BM_ComplementaryFilterStep);

void BM_Multilaterate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<Vec3d> anchors;
  for (int i = 0; i < n; ++i) {
    anchors.push_back(Vec3d(3.0 * std::cos(2.0 * M_PI * i / n), 3.0 * std::sin(2.0 * M_PI * i / n), i % 2 ? 2.8 : 0.2));
  }
  const Vec3d p(0.4, -0.3, 1.2);
  Rng rng(1);
  std::vector<std::vector<double>> ranges(64);
  for (auto& d : ranges) {
    for (const Vec3d& a : anchors) d.push_back((p - a).norm() + 0.134 * rng.Normal());
  }
  int k = 0;
  for (auto _ : state) {
    const MultilaterationResult r = Multilaterate(anchors, ranges[static_cast<std::size_t>(k++ & 63)]);
    benchmark::DoNotOptimize(r.p_W.x());
  }
}
BENCHMARK(BM_Multilaterate)->Arg(4)->Arg(8);

void BM_ImuSample(benchmark::State& state) {
  const ImuModel imu;
  ImuModelState st = imu.InitialState(1);
  TrueKinematics x;
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    benchmark::DoNotOptimize(imu.Sample(x, t, &st).accel_B.z());
  }
}
BENCHMARK(BM_ImuSample);

// A 20 s estimated-state closed loop: the Section 5.2 helix
// with SMC + SMC, IMU 1 kHz, UWB 100 Hz, through Simulate() as the tuner runs
// it. Arg 0: the paper's chain (ekf_position, paper_smc gains); 1: tightly
// coupled (ekf_ranges) with the gains tuned on estimated state (experiment_smc:
// the Table-4-fit gains lose that flight, which would time a shorter run).
void BM_EstimatedClosedLoopHelix20s(benchmark::State& state) {
  Scenario sc = io::ReadScenario(state.range(0) == 0 ? "experiment_helix_smc" : "experiment_helix_ranges");
  if (state.range(0) == 1) sc.gains = io::ReadGainsFile("experiment_smc").gains;
  for (auto _ : state) {
    const SimulationResult r = Simulate(sc);
    if (r.diverged) {
      state.SkipWithError("the flight diverged: the figure would time a shorter run");
      break;
    }
    benchmark::DoNotOptimize(r.metrics.position[0].iae);
  }
}
BENCHMARK(BM_EstimatedClosedLoopHelix20s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadsmc::estimation

BENCHMARK_MAIN();
