// Calibration benchmarks on seeded synthetic logs (tests/common/synthetic_log.h).
//
// Survey calibration of a 2-minute synthetic log (12,000 ranges to 8 anchors,
// 3 % NLOS outliers, truth dropouts): default (model selection over 7
// candidates, 5-fold cross-validation), and one given model.
#include <benchmark/benchmark.h>

#include "quadsmc/calibration/flight_calibration.h"
#include "quadsmc/calibration/imu_static_calibration.h"
#include "quadsmc/calibration/survey_calibration.h"
#include "tests/common/synthetic_log.h"

namespace {

void BM_SurveyCalibration2MinLog(benchmark::State& state) {
  quadsmc::calibration::SyntheticSurveyOptions o;
  o.seed = 2024;
  o.duration = 120.0;
  o.uwb_rate_hz = 100.0;  // 12,000 ranges
  const auto syn = quadsmc::calibration::MakeSurveyLog(o);
  const quadsmc::calibration::SurveyOptions s;
  for (auto _ : state) {
    auto out = quadsmc::calibration::RunSurveyCalibration(syn.log, s);
    benchmark::DoNotOptimize(out);
  }
  state.counters["ranges"] = static_cast<double>(syn.log.uwb.size());
}
BENCHMARK(BM_SurveyCalibration2MinLog)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SurveyCalibration2MinLogGivenModel(benchmark::State& state) {
  quadsmc::calibration::SyntheticSurveyOptions o;
  o.seed = 2024;
  o.duration = 120.0;
  o.uwb_rate_hz = 100.0;
  const auto syn = quadsmc::calibration::MakeSurveyLog(o);
  quadsmc::calibration::SurveyOptions s;
  s.select_model = false;  // shared bias + tag offset, as given
  for (auto _ : state) {
    auto out = quadsmc::calibration::RunSurveyCalibration(syn.log, s);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SurveyCalibration2MinLogGivenModel)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ImuStaticCalibration(benchmark::State& state) {
  quadsmc::calibration::SyntheticStaticImuOptions o;
  o.accel_bias_mps2 = {0.1, -0.1, 0.2};
  const auto log = quadsmc::calibration::MakeStaticImuLog(o);
  for (auto _ : state) {
    auto out = quadsmc::calibration::RunImuStaticCalibration(log, {});
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_ImuStaticCalibration)->Unit(benchmark::kMillisecond)->UseRealTime();

// Flight self-calibration (no truth) of a 90 s synthetic log: 9,000 ranges,
// IMU at 200 Hz, 900 keyframes. Target < 10 s.
void BM_FlightCalibration90sLog(benchmark::State& state) {
  quadsmc::calibration::SyntheticSurveyOptions o;
  o.seed = 2025;
  o.duration = 90.0;
  auto syn = quadsmc::calibration::MakeSurveyLog(o);
  syn.log.truth.reset();
  const quadsmc::calibration::FlightOptions f;
  for (auto _ : state) {
    auto out = quadsmc::calibration::RunFlightCalibration(syn.log, f);
    benchmark::DoNotOptimize(out);
  }
  state.counters["ranges"] = static_cast<double>(syn.log.uwb.size());
}
BENCHMARK(BM_FlightCalibration90sLog)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
