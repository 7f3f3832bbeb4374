// The controller on estimated state (quadsmc/core/estimation/estimated_state_controller.h): it
// tracks the Section 5.2 helix, is deterministic per seed, its EKF stays
// consistent in the loop, and a bad `estimation:` block names file, line, field.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/core/closed_loop.h"
#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "tests/common/temp_root.h"

namespace quadsmc {
namespace {

Scenario Experiment(EstimatorKind kind, std::uint64_t seed = 1, const std::string& ctrl = "smc") {
  Scenario sc = io::ReadScenario("experiment_helix_" + ctrl);
  sc.estimation.estimator = kind;
  sc.estimation.seed = seed;
  return sc;
}

double HorizontalRms(const SimulationResult& r) {
  return std::hypot(r.metrics.position[0].rms_last_half, r.metrics.position[1].rms_last_half) / std::sqrt(2.0);
}

// One raw UWB range has sigma sqrt(0.018) = 0.134 m (eq. 38). An estimator
// worth flying must place the vehicle better than one raw range does, so this
// is the bound on the RMS tracking error over the second half, per axis.
constexpr double kRawRangeSigma = 0.1341640786499874;

TEST(InLoop, TracksTheHelixOnEstimatedState) {
  // SMC + SMC with the Table-4-fit gains and the tightly coupled EKF drives
  // the gyro past its full scale (TightlyCoupledNeedsGainsTunedOnEstimatedState
  // below), so those gains fly the paper's chain here; PD + PD flies both.
  struct Case {
    const char* ctrl;
    EstimatorKind kind;
  };
  for (const Case c : {Case{"smc", EstimatorKind::kEkfPosition}, Case{"pd", EstimatorKind::kEkfPosition},
                       Case{"pd", EstimatorKind::kEkfRanges}}) {
    SCOPED_TRACE(std::string(c.ctrl) + (c.kind == EstimatorKind::kEkfPosition ? " ekf_position" : " ekf_ranges"));
    // GIVEN the Section 5.2 helix on perfect state and on estimated state
    Scenario perfect = Experiment(c.kind, 1, c.ctrl);
    perfect.state = StateSource::kTrue;
    const SimulationResult truth_run = Simulate(perfect);
    // WHEN it flies through Simulate() (the tuner's entry point)
    const SimulationResult r = Simulate(Experiment(c.kind, 1, c.ctrl));
    // THEN it completes, each axis tracks to better than one raw range sigma
    ASSERT_FALSE(r.diverged) << r.divergence_reason;
    for (int i = 0; i < 3; ++i) EXPECT_LT(r.metrics.position[i].rms_last_half, kRawRangeSigma) << "axis " << i;
    // AND the controller really reads the estimate: the error is larger than
    // on perfect state (the estimate's noise and lag reach the plant).
    EXPECT_GT(HorizontalRms(r), 2.0 * HorizontalRms(truth_run));
  }
  // The paper's chain filters each range with eq. (38), a random walk whose
  // steady gain is K = 0.072 at q = 1e-4, r = 0.018: at a range rate of 1 m/s
  // it lags by (1 - K)/K * 10 ms = 0.13 m. The tightly coupled EKF has no such
  // lag, so it must track better.
  EXPECT_LT(HorizontalRms(Simulate(Experiment(EstimatorKind::kEkfRanges, 1, "pd"))),
            HorizontalRms(Simulate(Experiment(EstimatorKind::kEkfPosition, 1, "pd"))));
}

TEST(InLoop, UwbLatencyMakesTheEstimateLagByAboutSpeedTimesLatency) {
  // GIVEN the helix (|v| ~ 1 m/s) on the tightly coupled EKF, with the ranges fresh or 50 ms old
  Scenario fresh = Experiment(EstimatorKind::kEkfRanges, 1, "pd");
  fresh.duration_s = 10.0;
  Scenario late = fresh;
  late.vehicle.sensor_latency.uwb_s = 0.050;
  const SimulationResult a = Simulate(fresh);
  const SimulationResult b = Simulate(late);
  ASSERT_FALSE(a.diverged);
  ASSERT_FALSE(b.diverged);
  ASSERT_TRUE(a.estimation.has_value() && b.estimation.has_value());
  const double rms_fresh = a.estimation->PositionErrorRms(), rms_late = b.estimation->PositionErrorRms();
  std::printf("estimate position error RMS: fresh %.4f m, 50 ms late %.4f m\n", rms_fresh, rms_late);
  // THEN the filter, fusing each range as if current, places the vehicle where it was: an error
  // of the order of |v| L = 0.05 m on top of the fresh one. Half of it is the bound: the EKF
  // weighs the late range against its own (fresh) IMU prediction, which keeps part of the lag out.
  EXPECT_GT(rms_late, rms_fresh + 0.5 * 1.0 * 0.050);
  // And latency that is not a whole number of inner periods is refused.
  late.vehicle.sensor_latency.uwb_s = 0.0505;
  EXPECT_THROW(Simulate(late), std::invalid_argument);
}

void ExpectBitIdentical(const RunMetrics& a, const RunMetrics& b) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.position[i].iae, b.position[i].iae);
    EXPECT_EQ(a.position[i].std_dev, b.position[i].std_dev);
    EXPECT_EQ(a.position[i].min, b.position[i].min);
    EXPECT_EQ(a.position[i].max, b.position[i].max);
    EXPECT_EQ(a.attitude[i].ise, b.attitude[i].ise);
  }
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.inputs[i].isci, b.inputs[i].isci);
}

TEST(InLoop, SameSeedGivesBitIdenticalMetricsAndLogs) {
  for (EstimatorKind kind : {EstimatorKind::kEkfPosition, EstimatorKind::kEkfRanges}) {
    SensorRecord rec_a, rec_b;
    const SimulationResult a = SimulateEstimated(Experiment(kind, 7), {}, &rec_a);
    const SimulationResult b = SimulateEstimated(Experiment(kind, 7), {}, &rec_b);
    ExpectBitIdentical(a.metrics, b.metrics);
    ASSERT_EQ(rec_a.uwb.size(), rec_b.uwb.size());
    for (std::size_t i = 0; i < rec_a.uwb.size(); ++i) ASSERT_EQ(rec_a.uwb[i].range_m, rec_b.uwb[i].range_m);
    ASSERT_EQ(rec_a.imu.size(), rec_b.imu.size());
    EXPECT_EQ(rec_a.imu.back().accel_B, rec_b.imu.back().accel_B);
    // A different seed is a different flight.
    const SimulationResult c = Simulate(Experiment(kind, 8));
    EXPECT_NE(a.metrics.position[0].iae, c.metrics.position[0].iae);
  }
}

TEST(InLoop, RecordHasOneSamplePerStep) {
  SensorRecord rec;
  // A flight that completes (PD + PD flies every seed with this filter).
  const Scenario sc = Experiment(EstimatorKind::kEkfRanges, 1, "pd");
  ASSERT_FALSE(SimulateEstimated(sc, {}, &rec).diverged);
  // 20 s: IMU samples cover [t_k, t_k+1] for k = 0 .. 19998 (the last step
  // ends at 19.999 s); UWB slots at 0, 10 ms, ..., 19.99 s, 4 anchors each.
  EXPECT_EQ(rec.imu.size(), 19999u);
  EXPECT_EQ(rec.truth.size(), 2000u);
  EXPECT_EQ(rec.uwb.size(), 8000u);
  EXPECT_DOUBLE_EQ(rec.imu[1].t_s - rec.imu[0].t_s, 1e-3);
}

TEST(InLoop, WhatAFlightAccumulatesLivesInItsMemory) {
  // GIVEN one const controller on estimated state (PD + PD behind the
  // tightly coupled EKF, a flight that completes)
  const Scenario sc = Experiment(EstimatorKind::kEkfRanges, 3, "pd");
  const CascadeController cascade(PdController(std::get<PdGains>(sc.gains), NominalModelOf(sc.vehicle)),
                                  CascadeSettingsOf(sc));
  using Controller = EstimatedStateController<CascadeController<PdController>>;
  const Controller fc(cascade, sc.estimation, sc.vehicle.gravity_mps2);
  // WHEN it flies the scenario twice, each flight from a fresh memory
  Controller::Memory first{}, second{};
  const SimulationResult a = SimulateClosedLoop(sc, fc, {}, &first);
  const SimulationResult b = SimulateClosedLoop(sc, fc, {}, &second);
  ASSERT_FALSE(a.diverged) << a.divergence_reason;
  // THEN each memory holds one flight's diagnostics (a sink shared through
  // the const controller would hold both flights' counts in the second):
  // one IMU sample per step after the first (19999 in 20 s) and one UWB step
  // per outer step (2000)
  EXPECT_EQ(first.est.diagnostics.imu_samples, 19999);
  EXPECT_EQ(first.est.diagnostics.uwb_steps, 2000);
  EXPECT_EQ(second.est.diagnostics.imu_samples, first.est.diagnostics.imu_samples);
  EXPECT_EQ(second.est.diagnostics.updates_accepted, first.est.diagnostics.updates_accepted);
  EXPECT_EQ(second.est.diagnostics.sum_sq_position_error_m2, first.est.diagnostics.sum_sq_position_error_m2);
  ExpectBitIdentical(a.metrics, b.metrics);
  // AND a controller that does not record leaves the record empty, while
  // Simulate() reports the same diagnostics as the memory holds.
  EXPECT_TRUE(first.est.record.imu.empty());
  const SimulationResult via_simulate = Simulate(sc);
  ASSERT_TRUE(via_simulate.estimation.has_value());
  EXPECT_EQ(via_simulate.estimation->updates_accepted, first.est.diagnostics.updates_accepted);
  EXPECT_EQ(via_simulate.estimation->sum_sq_velocity_error_m2ps2, first.est.diagnostics.sum_sq_velocity_error_m2ps2);
}

// Wilson-Hilferty: the p-quantile of chi2(k) for normal quantile z.
double ChiSquareQuantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}

TEST(InLoop, TightlyCoupledEkfIsConsistentInTheLoop) {
  // GIVEN N seeded closed-loop PD + PD flights with the tightly coupled EKF
  constexpr int kRuns = 12;
  constexpr int kDim = 15;
  std::vector<double> sum;  // per UWB step, sum over runs of NEES
  std::vector<double> t;
  for (int run = 0; run < kRuns; ++run) {
    SensorRecord rec;
    Scenario sc = Experiment(EstimatorKind::kEkfRanges, 100 + run, "pd");
    // The filter's bias priors equal the IMU's turn-on bias spread (the
    // scenario default 0.1 m/s^2 is twice it: conservative, NEES below 15).
    sc.estimation.initial_sigmas.b_a_mps2 = sc.estimation.imu.accel.initial_bias_sigma;
    sc.estimation.initial_sigmas.b_g_radps = sc.estimation.imu.gyro.initial_bias_sigma;
    const SimulationResult r = SimulateEstimated(sc, {}, &rec);
    ASSERT_FALSE(r.diverged);
    if (sum.empty()) sum.assign(rec.nees.size(), 0.0), t = rec.nees_t;
    ASSERT_EQ(rec.nees.size(), sum.size());
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += rec.nees[i];
  }
  // THEN the run-averaged NEES at checkpoints every 0.5 s (independent enough:
  // the position error decorrelates in ~0.1 s) lies in the two-sided 95%
  // interval of chi2(N * 15) / N at most checkpoints. The truth is the plant,
  // not the filter's model (quantisation, held samples over a moving
  // attitude), so allow 80% inside where an exact model would give 95%, and
  // bound the time-averaged NEES to 10% of the dimension.
  const double lo = ChiSquareQuantile(kRuns * kDim, -1.96) / kRuns;
  const double hi = ChiSquareQuantile(kRuns * kDim, 1.96) / kRuns;
  int inside = 0, checked = 0;
  double mean = 0.0;
  for (std::size_t i = 0; i < sum.size(); i += 50) {
    const double avg = sum[i] / kRuns;
    ++checked;
    inside += (avg >= lo && avg <= hi) ? 1 : 0;
    mean += avg;
  }
  mean /= checked;
  RecordProperty("mean_nees", std::to_string(mean));
  EXPECT_GE(inside, static_cast<int>(0.8 * checked))
      << "inside " << inside << " of " << checked << " [" << lo << ", " << hi << "]";
  EXPECT_NEAR(mean, kDim, 0.1 * kDim);
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  std::filesystem::create_directories(quadsmc::test::TempRoot());
  const auto p = quadsmc::test::TempRoot() / name;
  std::ofstream(p) << text;
  return p.string();
}

void ExpectInputError(const std::string& yaml, const std::string& file_line, const std::string& field) {
  const std::string path = WriteTemp("quadsmc_in_loop_bad.yaml", yaml);
  try {
    io::ReadScenario(path);
    FAIL() << "accepted:\n" << yaml;
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":" + file_line), std::string::npos) << what;
    EXPECT_NE(what.find(field), std::string::npos) << what;
  }
}

TEST(InLoop, BadEstimationConfigNamesFileLineField) {
  const std::string head = "name: bad\ntrajectory: {type: helix}\nstate: estimated\n";
  ExpectInputError(head + "estimation:\n  estimator: kalman\n", "5", "estimation.estimator");
  ExpectInputError(head + "estimation:\n  sensors:\n    uwb:\n      noise_variance_m2: -1\n", "7",
                   "estimation.sensors.uwb.noise_variance_m2");
  ExpectInputError(head +
                       "estimation:\n  sensors:\n    uwb:\n      anchors:\n        - {id: 0, position_m: [0, 0, 0]}\n"
                       "        - {id: 0, position_m: [1, 0, 0]}\n",
                   "9", "estimation.sensors.uwb.anchors[1].id");
  ExpectInputError(
      head + "estimation:\n  sensors:\n    uwb:\n      anchors:\n        - {id: 0, position_m: [0, 0, 0]}\n", "8",
      "estimation.sensors.uwb.anchors");
  ExpectInputError(head + "estimation:\n  sensors:\n    imu: {rate_hz: 500}\n", "5", "estimation.sensors.imu.rate_hz");
  ExpectInputError(head + "estimation:\n  senors: {}\n", "5", "estimation.senors");
  ExpectInputError("name: bad\ntrajectory: {type: helix}\nstate: maybe\n", "3", "state");
}

Scenario Ranges(std::uint64_t seed, const std::string& gains) {
  Scenario sc = io::ReadScenario("experiment_helix_ranges");
  sc.estimation.seed = seed;
  sc.gains = io::ReadGainsFile(gains).gains;
  return sc;
}

TEST(InLoop, TightlyCoupledNeedsGainsTunedOnEstimatedState) {
  // The Table-4-fit outer gains have a boundary layer phi = 0.1 m/s with
  // eta = 4.79 m/s^2: inside it the switching term is a velocity gain
  // eta/phi = 48 1/s. The tightly coupled EKF's velocity error is ~0.025 m/s
  // per axis and nearly white at the 100 Hz UWB rate, so the commanded
  // acceleration jumps by ~1.2 m/s^2 (~7 deg of tilt) every outer step; the
  // inner loop chases those steps with body rates past the MPU6000's
  // +-1000 deg/s and the estimators, fed clipped rates, lose the attitude.
  // GIVEN seed 101 (one of those that diverged before the EKF knew about
  // clipping) WHEN those gains fly THEN the diagnostics show the saturated gyro.
  const SimulationResult paper = Simulate(Ranges(101, "paper_smc"));
  ASSERT_TRUE(paper.estimation.has_value());
  EXPECT_GT(paper.estimation->GyroClippedShare(), 0.01) << "measured ~20 % of the samples";
  // GIVEN the gains `quadsmc tune --config data/tuning/estimated_state.yaml`
  // found on 3 training seeds (outer phi_xy 0.78 m/s: eta/phi = 7.8 1/s),
  // WHEN they fly 12 unseen sensor seeds, THEN every flight completes, tracks
  // each axis better than one raw range sigma, and the gyro stays in range
  // except for the take-off transient (1 m initial offset; < 0.5 % of samples).
  double ratio_sum = 0.0;
  for (std::uint64_t seed = 100; seed < 112; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimulationResult r = Simulate(Ranges(seed, "experiment_smc"));
    ASSERT_FALSE(r.diverged) << r.divergence_reason;
    for (int i = 0; i < 3; ++i) EXPECT_LT(r.metrics.position[i].rms_last_half, kRawRangeSigma) << "axis " << i;
    ASSERT_TRUE(r.estimation.has_value());
    EXPECT_LT(r.estimation->GyroClippedShare(), 0.005);
    EXPECT_LT(r.estimation->GatedShare(), 0.01) << "a 0.999 gate on a consistent filter rejects ~0.1 %";
    ratio_sum += r.estimation->VelocityErrorRmsPerAxis() / r.estimation->MeanVelocitySigma();
  }
  // The EKF's own velocity sigma must describe its real error: over 12 runs
  // of ~20 independent error correlation times each (EKF time constant ~1 s),
  // the RMS ratio has a spread of ~1/sqrt(2 * 240) = 5 %; +-25 % allows for
  // the linearisation and the complementary-filter attitude the controller
  // flies on (measured 1.08).
  EXPECT_GT(ratio_sum / 12.0, 0.8);
  EXPECT_LT(ratio_sum / 12.0, 1.25);
}

}  // namespace
}  // namespace quadsmc
