// Gains tuned on instantaneous motors can be too stiff for real ones: the
// attitude loop's bandwidth meets the motor lag. This test shows it on the
// realistic vehicle and shows that tuning with the lag in the loop fixes it.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/tuning/tuner.h"
#include "tests/common/hover_step.h"
#include "tests/common/temp_root.h"

namespace quadsmc::tuning {
namespace {

// Stiff inner loop: beta = lambda = 60 1/s. Linearised per axis (e_R ~ theta,
// s = beta theta + w) the ideal loop has poles -beta and -lambda; a thrust lag
// tau adds the term tau p^3, and Routh's criterion then needs
// 1 / beta + 1 / lambda > tau, 0.033 s here against 25 ms of motor lag plus
// 1 ms of computation delay and the rotor-speed nonlinearity: little margin.
SmcGains StiffGains() {
  SmcGains g;
  g.outer.c = g.outer.k = Vec3d::Constant(2.0);
  g.outer.eta = Vec3d::Constant(1.0);
  g.outer.phi = Vec3d::Constant(0.5);
  g.inner.beta = g.inner.lambda = Vec3d::Constant(60.0);
  return g;
}

Scenario Step(const VehicleParams& v, const SmcGains& g) { return quadsmc::test::HoverStepScenario(v, g, 4.0); }

VehicleParams WithoutActuation(VehicleParams v) {
  v.motor_dynamics = MotorDynamics{};
  v.computation_delay_periods = 0;
  v.sensor_latency = SensorLatency{};
  return v;
}

// The step is along x, so pitch is the excited axis.
constexpr int kPitch = 1;

struct Oscillation {
  double amplitude_rad{0.0};  ///< half the peak-to-peak attitude error e_R[axis] over the late window
  double frequency_hz{0.0};   ///< from the zero crossings of e_R[axis] over the late window
};

Oscillation MeasureLateOscillation(const SimulationResult& r, double t_from, int axis) {
  double lo = 0.0, hi = 0.0, first = -1.0, last = -1.0;
  int crossings = 0;
  for (std::size_t i = 1; i < r.log.size(); ++i) {
    if (r.log[i].t_s < t_from) continue;
    const double e = r.log[i].e_R_B[axis], e_prev = r.log[i - 1].e_R_B[axis];
    lo = std::min(lo, e);
    hi = std::max(hi, e);
    if ((e_prev < 0.0) != (e < 0.0)) {
      if (first < 0.0) first = r.log[i].t_s;
      last = r.log[i].t_s;
      ++crossings;
    }
  }
  Oscillation o;
  o.amplitude_rad = 0.5 * (hi - lo);
  if (crossings >= 3) o.frequency_hz = 0.5 * (crossings - 1) / (last - first);
  return o;
}

TEST(MotorLag, StiffGainsStableWithIdealMotorsLimitCycleWithRealOnesAndTuningWithTheLagFixesIt) {
  const VehicleParams real = io::ReadVehicle("quad_2kg_realistic");
  ASSERT_GT(real.motor_dynamics.time_constant_s, 0.0);
  SimulationOptions log;
  log.record_log = true;
  log.log_rate_hz = 1000.0;  // every step: the cycle is tens of Hz

  // GIVEN the stiff gains on the same airframe with instantaneous motors: a clean step
  const SimulationResult ideal = Simulate(Step(WithoutActuation(real), StiffGains()), log);
  ASSERT_FALSE(ideal.diverged);
  // 1e-4: the attitude error of a settled hover is rounding-level; a cycle is 1e3 times larger.
  EXPECT_LT(ideal.metrics.attitude_error_rms_last_half, 1e-4);
  EXPECT_LT(MeasureLateOscillation(ideal, 2.0, kPitch).amplitude_rad, 1e-3);

  // WHEN the motors lag (25 ms), the command is one period late and the rotor speed is limited
  const SimulationResult lagged = Simulate(Step(real, StiffGains()), log);
  // THEN the loop no longer settles: a sustained oscillation, held up by the motor limits (measured:
  // pitch error amplitude 0.89 rad at 0.65 Hz, motors at a limit 87 % of the time; a tumbling cycle
  // that the 1.9 N m of pitch authority bounds, not a small chatter)
  const Oscillation cycle = MeasureLateOscillation(lagged, 2.0, kPitch);
  RecordProperty("limit_cycle_amplitude_rad", std::to_string(cycle.amplitude_rad));
  RecordProperty("limit_cycle_frequency_hz", std::to_string(cycle.frequency_hz));
  std::printf("limit cycle: diverged %d, amplitude %.4f rad, frequency %.2f Hz, saturation share %.3f\n",
              lagged.diverged ? 1 : 0, cycle.amplitude_rad, cycle.frequency_hz, lagged.metrics.motor_saturation_share);
  EXPECT_TRUE(lagged.diverged || cycle.amplitude_rad > 0.05) << cycle.amplitude_rad;
  if (!lagged.diverged) {
    // At least one full cycle in the 2 s window: sustained, not a decaying transient.
    EXPECT_GT(cycle.frequency_hz, 0.25);
    EXPECT_GT(lagged.metrics.motor_saturation_share, 0.5);
  }

  // WHEN the inner gains are tuned on the lagged vehicle (reduced size: one 4 s step, 40 evaluations)
  const auto dir = quadsmc::test::FreshTempDir("motor_lag_tuning");
  std::filesystem::create_directories(dir);
  {
    std::ofstream g(dir / "stiff.yaml");
    g << "schema: quadsmc.gains/1\ncontroller: smc\n"
         "outer: {c: [2, 2, 2], k: [2, 2, 2], eta: [1, 1, 1], phi: [0.5, 0.5, 0.5]}\n"
         "inner: {beta: [60, 60, 60], lambda: [60, 60, 60], gamma: [0.1, 0.1, 0.1], phi: [0.1, 0.1, 0.1], "
         "epsilon: 0.5}\n";
  }
  const std::string config =
      "schema: quadsmc.tuning/1\n"
      "start_gains: stiff.yaml\n"
      "vehicle: quad_2kg_realistic\n"
      "parameters:\n"
      "  - {gain: inner.beta, axes: all, lower: 2, upper: 80}\n"
      "  - {gain: inner.lambda, axes: all, lower: 2, upper: 80}\n"
      "training:\n"
      "  trajectories:\n"
      "    - name: step\n"
      "      trajectory: {type: step, from_m: [0, 0, 1], to_m: [0.2, 0, 1], t_step_s: 0.5}\n"
      "      initial_position_m: [0, 0, 1]\n"
      "      duration_s: 4\n"
      "constraints: {mode: auto, max_tilt_deg: 35, max_saturation_share: 0.05}\n"
      "search:\n"
      "  seed: 3\n"
      "  restarts: 0\n"
      "  stages:\n"
      "    - {algorithm: LN_COBYLA, max_evaluations: 40, initial_step: 0.3}\n"
      "report: {sensitivity: false, plots: false}\n";
  TuningRunOptions opt;
  opt.threads = 1;
  const TuningOutcome o = RunTuning(ParseTuningConfig(config, (dir / "test.yaml").string(), dir.string()), opt);
  std::filesystem::remove_all(dir);
  const SmcGains tuned = std::get<SmcGains>(o.smc.tuned);
  std::printf("tuned inner beta %.2f lambda %.2f, cost %.4g -> %.4g\n", tuned.inner.beta[0], tuned.inner.lambda[0],
              o.smc.train_start.penalised, o.smc.train_tuned.penalised);

  // THEN the tuned gains settle on the lagged vehicle: no divergence, no cycle
  EXPECT_LT(o.smc.train_tuned.penalised, o.smc.train_start.penalised);
  const SimulationResult fixed = Simulate(Step(real, tuned), log);
  ASSERT_FALSE(fixed.diverged);
  const Oscillation after = MeasureLateOscillation(fixed, 2.0, kPitch);
  std::printf("tuned on the lagged vehicle: amplitude %.2e rad, saturation share %.3f\n", after.amplitude_rad,
              fixed.metrics.motor_saturation_share);
  // 1e-3 rad: a settled hover with lag keeps only the rounding-level error of the ideal one.
  EXPECT_LT(after.amplitude_rad, 1e-3);
  EXPECT_LT(fixed.metrics.attitude_error_rms_last_half, 1e-3);
  // And the margin criterion above now holds with room: 1/beta + 1/lambda > tau.
  EXPECT_GT(1.0 / tuned.inner.beta[0] + 1.0 / tuned.inner.lambda[0], real.motor_dynamics.time_constant_s);
}

}  // namespace
}  // namespace quadsmc::tuning
