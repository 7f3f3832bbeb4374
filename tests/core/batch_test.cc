#include "quadsmc/core/batch/batch_simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#if !defined(QUADSMC_BATCH_STATIC)
#include <hwy/targets.h>
#endif

#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/scenario_io.h"
#include "tests/common/simulation_equality.h"

namespace quadsmc {
namespace {

// Agreement of a batch lane with Simulate(). Both run the same IEEE operations
// in nearly the same order (sin, cos and atan2 come from the same libm, lane by
// lane); the rest is where a sum is associated differently (a few ulp per step,
// damped by the closed loop). 1e-9 relative is the engine's stated contract.
constexpr double kRelTol = 1e-9;
// Errors that are exactly zero in one path can be ~1e-18 in the other (an
// entry of R_e that cancels); below this absolute size two values count as equal.
constexpr double kAbsFloor = 1e-15;

bool Close(double scalar, double batch, double abs_floor = kAbsFloor) {
  if (std::isnan(scalar) || std::isnan(batch)) return std::isnan(scalar) == std::isnan(batch);
  const double tol = kRelTol * std::max(std::abs(scalar), std::abs(batch)) + abs_floor;
  return std::abs(scalar - batch) <= tol;
}

void ExpectClose(double scalar, double batch, const std::string& what, double abs_floor = kAbsFloor) {
  EXPECT_TRUE(Close(scalar, batch, abs_floor)) << what << ": scalar " << scalar << " batch " << batch;
}

// Calls f(x, y, what) on every metric of two results and on the final position.
template <class F>
void ForEachMetric(const SimulationResult& s, const SimulationResult& b, const std::string& name, F f) {
  const RunMetrics& x = s.metrics;
  const RunMetrics& y = b.metrics;
  for (int i = 0; i < 3; ++i) {
    for (const auto& [ex, ey, kind] : {std::tuple{&x.position[i], &y.position[i], "position"},
                                       std::tuple{&x.attitude[i], &y.attitude[i], "attitude"}}) {
      const std::string w = name + " " + kind + "[" + std::to_string(i) + "].";
      f(ex->iae, ey->iae, w + "iae");
      f(ex->ise, ey->ise, w + "ise");
      f(ex->mae, ey->mae, w + "mae");
      f(ex->rms_last_half, ey->rms_last_half, w + "rms_last_half");
      f(ex->overshoot, ey->overshoot, w + "overshoot");
      f(ex->settling_time_s, ey->settling_time_s, w + "settling_time_s");
      f(ex->min, ey->min, w + "min");
      f(ex->max, ey->max, w + "max");
      f(ex->share_within_band, ey->share_within_band, w + "share_within_band");
      f(ex->std_dev, ey->std_dev, w + "std_dev");
    }
  }
  for (int j = 0; j < 4; ++j) {
    const std::string w = name + " inputs[" + std::to_string(j) + "].";
    f(x.inputs[j].isci, y.inputs[j].isci, w + "isci");
    f(x.inputs[j].max_abs, y.inputs[j].max_abs, w + "max_abs");
    f(x.inputs[j].chattering, y.inputs[j].chattering, w + "chattering");
  }
  f(x.attitude_error_rms_last_half, y.attitude_error_rms_last_half, name + " attitude_error_rms_last_half");
  f(x.max_tilt_rad, y.max_tilt_rad, name + " max_tilt_rad");
  f(x.motor_saturation_share, y.motor_saturation_share, name + " motor_saturation_share");
  f(x.duration_s, y.duration_s, name + " duration_s");
  for (int i = 0; i < 3; ++i) f(s.final_state.p_WB[i], b.final_state.p_WB[i], name + " final p_WB");
}

void ExpectMetricsClose(const SimulationResult& s, const SimulationResult& b, const std::string& name) {
  EXPECT_EQ(s.diverged, b.diverged) << name;
  EXPECT_EQ(s.diverged_at_s, b.diverged_at_s) << name;
  EXPECT_EQ(s.divergence_reason, b.divergence_reason) << name;
  ForEachMetric(s, b, name, [](double x, double y, const std::string& what) { ExpectClose(x, y, what); });
}

// The same with the floors of a run whose motors lag: the lag acts on the four motor thrusts,
// so an input that is exactly zero in exact arithmetic (the thrust of an attitude-only run)
// carries the rounding noise of the motor thrusts, whose size is that of the largest input;
// its indices are compared to 1e-9 of that size. The final position of an attitude-only run is
// rounding drift: the ulp of g (1.8e-15 m/s^2) integrated twice over 4 s is 1.4e-14 m, and
// 1e-12 m leaves a margin of 70.
void ExpectLaggedMetricsClose(const SimulationResult& s, const SimulationResult& b, const std::string& name) {
  EXPECT_EQ(s.diverged, b.diverged) << name;
  EXPECT_EQ(s.diverged_at_s, b.diverged_at_s) << name;
  EXPECT_EQ(s.divergence_reason, b.divergence_reason) << name;
  double input_scale = 0.0;
  for (const InputIndices& in : s.metrics.inputs) input_scale = std::max(input_scale, in.max_abs);
  ForEachMetric(s, b, name, [&](double x, double y, const std::string& what) {
    const bool input = what.find(" inputs[") != std::string::npos;
    const bool final_position = what.find(" final p_WB") != std::string::npos;
    ExpectClose(x, y, what, input ? kRelTol * input_scale + kAbsFloor : final_position ? 1e-12 : kAbsFloor);
  });
}

// The geometric PID with its attitude integral on (off by default), so that
// both integrals and their clamps are exercised.
PidGains PidWithAttitudeIntegral() {
  PidGains g;
  g.kI_R = Vec3d::Constant(4.0);
  return g;
}

// Every built-in scenario on true state, with its own controller and with the
// other laws: SMC+SMC, PD+PD and the geometric PID (every second scenario with
// its attitude integral on).
std::vector<Scenario> BuiltInTrueStateScenarios() {
  std::vector<Scenario> out;
  int index = 0;
  for (const std::string& name : io::EmbeddedNames("scenarios")) {
    Scenario sc = io::ReadScenario(name);
    sc.state = StateSource::kTrue;
    out.push_back(sc);
    const std::string own = name;
    if (!std::holds_alternative<SmcGains>(sc.gains)) {
      sc.gains = SmcGains{};
      sc.name = own + "/smc";
      out.push_back(sc);
    }
    if (!std::holds_alternative<PdGains>(sc.gains)) {
      sc.gains = PdGains{};
      sc.name = own + "/pd";
      out.push_back(sc);
    }
    sc.gains = index++ % 2 == 0 ? PidGains{} : PidWithAttitudeIntegral();
    sc.name = own + "/pid";
    out.push_back(sc);
  }
  return out;
}

// True when Simulate() itself moves by more than the batch tolerance for a
// 1e-15 m change of the initial position: rounding-level differences (an
// operation associated differently) grow to O(1) in such a run. The saturated
// hover under a gust (86 % of the steps saturated, 135 degrees of tilt) is one.
bool IllConditioned(const Scenario& sc) {
  Scenario nudged = sc;
  nudged.initial_state.p_WB.x() += 1e-15;
  const SimulationResult a = Simulate(sc);
  const SimulationResult b = Simulate(nudged);
  const double x = a.metrics.position[0].iae, y = b.metrics.position[0].iae;
  return a.diverged != b.diverged || std::abs(x - y) > kRelTol * std::max(std::abs(x), std::abs(y)) + kAbsFloor;
}

// True when a 1e-15 m change of the initial position moves any metric of Simulate() (or the
// divergence) by more than the batch tolerance: the run amplifies rounding-level differences, so
// two paths that differ in the last bits cannot agree to 1e-9 on it. Lag in the loop makes
// such runs common (a limit cycle behind the motors, metrics that are rounding noise around zero).
bool AnyMetricIllConditioned(const Scenario& sc) {
  Scenario nudged = sc;
  nudged.initial_state.p_WB.x() += 1e-15;
  const SimulationResult a = Simulate(sc);
  const SimulationResult b = Simulate(nudged);
  bool sensitive = a.diverged != b.diverged || a.diverged_at_s != b.diverged_at_s;
  ForEachMetric(a, b, sc.name, [&](double x, double y, const std::string&) { sensitive = sensitive || !Close(x, y); });
  return sensitive;
}

// GIVEN every built-in scenario under SMC+SMC, PD+PD and the geometric PID
// WHEN the compatible ones run together as one batch per (duration, rates)
// THEN every lane agrees with its own Simulate() on every metric.
TEST(Batch, AgreesWithScalarOnEveryBuiltInScenarioAndEveryController) {
  std::map<std::tuple<double, double, double, int>, std::vector<Scenario>> groups;
  int batched = 0;
  for (const Scenario& sc : BuiltInTrueStateScenarios()) {
    if (!BatchUnsupportedReason(sc).empty()) continue;
    groups[{sc.duration_s, sc.rates.inner_hz, sc.rates.outer_hz, sc.rates.substeps}].push_back(sc);
    ++batched;
  }
  EXPECT_GE(batched, 30) << "the built-in scenarios should nearly all be batchable";
  int ill_conditioned = 0;
  for (const auto& [key, scenarios] : groups) {
    const std::vector<SimulationResult> batch = SimulateBatch(scenarios);
    ASSERT_EQ(batch.size(), scenarios.size());
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      if (!IllConditioned(scenarios[i])) {
        ExpectMetricsClose(Simulate(scenarios[i]), batch[i], scenarios[i].name);
        continue;
      }
      // A run whose own sensitivity to a 1e-15 m change of the start exceeds
      // the tolerance cannot be compared at 1e-9 over its full length; it is
      // compared over its first second, before the amplification builds up.
      ++ill_conditioned;
      Scenario first_second = scenarios[i];
      first_second.duration_s = 1.0;
      const std::vector<Scenario> one{first_second};
      ExpectMetricsClose(Simulate(first_second), SimulateBatch(one)[0], first_second.name + " (first second)");
    }
  }
  EXPECT_LE(ill_conditioned, 3) << "only the saturated gust scenario is known to be chaotic";
}

// Every built-in true-state scenario (cut to 4 s: a model term is checked, not the long run), once
// as it is and once as `make_variant` changes it (named name + suffix), the two kinds mixed in the
// batches of equal duration and rates; every lane is compared with its own Simulate() to the
// engine's 1e-9. A variant that is ill-conditioned itself (AnyMetricIllConditioned) is left out when
// `drop_ill_conditioned_variants`. Returns the number of variants compared.
template <class MakeVariant>
int ExpectVariantsAgreeWithScalarBesideTheOriginals(const std::string& suffix, MakeVariant make_variant,
                                                    bool drop_ill_conditioned_variants) {
  std::map<std::tuple<double, double, double, int>, std::vector<Scenario>> groups;
  int variants = 0;
  for (const std::string& name : io::EmbeddedNames("scenarios")) {
    Scenario sc = io::ReadScenario(name);
    sc.state = StateSource::kTrue;
    sc.duration_s = std::min(sc.duration_s, 4.0);
    if (!BatchUnsupportedReason(sc).empty() || IllConditioned(sc)) continue;
    const auto key = std::tuple{sc.duration_s, sc.rates.inner_hz, sc.rates.outer_hz, sc.rates.substeps};
    groups[key].push_back(sc);
    make_variant(sc);
    sc.name += suffix;
    if (drop_ill_conditioned_variants && AnyMetricIllConditioned(sc)) continue;
    groups[key].push_back(sc);
    ++variants;
  }
  for (const auto& [key, scenarios] : groups) {
    const std::vector<SimulationResult> batch = SimulateBatch(scenarios);
    EXPECT_EQ(batch.size(), scenarios.size());
    for (std::size_t i = 0; i < scenarios.size() && i < batch.size(); ++i) {
      ExpectMetricsClose(Simulate(scenarios[i]), batch[i], scenarios[i].name);
    }
  }
  return variants;
}

// GIVEN the built-in true-state scenarios, each once as it is and once with a
//   rotor drag D (body frame, anisotropic, so R D R^T differs from D) on its vehicle
// WHEN the two kinds run mixed in the same batches (lanes with D = 0 beside lanes with D)
// THEN every lane agrees with its own Simulate() to the engine's 1e-9.
TEST(Batch, RotorDragLanesAgreeWithScalarBesideLanesWithout) {
  const int with_drag = ExpectVariantsAgreeWithScalarBesideTheOriginals(
      "/rotor_drag",
      [](Scenario& sc) { sc.vehicle.rotor_drag_B_Ns_per_m = sc.vehicle.mass_kg * Vec3d(0.35, 0.25, 0.05); }, false);
  EXPECT_GE(with_drag, 8) << "most built-in scenarios should be batchable with rotor drag";
}

// A vehicle's inertia with products of inertia: its principal axes turned off the body axes by
// Q (0.2, -0.1 and 0.15 rad about x, y, z), J' = Q J Q^T, the same principal moments. The batch
// runs the inertia products in full only when some lane needs them, so this checks that path.
Mat3d WithProductsOfInertia(const Mat3d& J) {
  const Mat3d Q = (Eigen::AngleAxisd(0.2, Vec3d::UnitX()) * Eigen::AngleAxisd(-0.1, Vec3d::UnitY()) *
                   Eigen::AngleAxisd(0.15, Vec3d::UnitZ()))
                      .toRotationMatrix();
  return Q * J * Q.transpose();
}

// GIVEN the built-in true-state scenarios, each once as it is and once with products of inertia
//   on its vehicle (the plant's and the controller's nominal inertia)
// WHEN the two kinds run mixed in the same batches
// THEN every lane agrees with its own Simulate() to the engine's 1e-9. A variant whose own metrics
// move by more than 1e-9 under a 1e-15 m nudge of its start cannot be compared at 1e-9 and is left
// out (measured: the rectangle's max tilt, 8e-6 rad, the arccosine of a cosine within 4e-11 of 1,
// where one ulp of the cosine is 2e-6 of the angle).
TEST(Batch, FullInertiaLanesAgreeWithScalarBesideDiagonalLanes) {
  const int full = ExpectVariantsAgreeWithScalarBesideTheOriginals(
      "/products_of_inertia",
      [](Scenario& sc) { sc.vehicle.inertia_B_kgm2 = WithProductsOfInertia(sc.vehicle.inertia_B_kgm2); }, true);
  EXPECT_GE(full, 8) << "most built-in scenarios should be batchable with products of inertia";
}

// The actuator variants of the lag-and-delay test: a thrust lag with a one-period delay, the
// rotor-speed model of a 2 kg airframe (lag, speed limit) with a two-period delay, and a lag
// faster than half a step (0.4 ms at 1 kHz: the plant step is split into more RK4 steps).
std::vector<Scenario> ActuatedVariants(const Scenario& base) {
  std::vector<Scenario> out;
  Scenario thrust_lag = base;
  thrust_lag.vehicle.motor_dynamics.time_constant_s = 0.02;
  thrust_lag.vehicle.computation_delay_periods = 1;
  thrust_lag.name += "/thrust_lag_delay1";
  out.push_back(thrust_lag);
  Scenario rotor = base;
  rotor.vehicle.motor_dynamics.time_constant_s = 0.025;
  // k_f so that the hover thrust needs a third of the speed limit's thrust.
  const double w_max = 1071.0;
  rotor.vehicle.motor_dynamics.thrust_coefficient_N_per_radps2 =
      3.0 * base.vehicle.mass_kg * base.vehicle.gravity_mps2 / (4.0 * w_max * w_max);
  rotor.vehicle.motor_dynamics.max_speed_radps = w_max;
  rotor.vehicle.computation_delay_periods = 2;
  rotor.name += "/rotor_speed_delay2";
  out.push_back(rotor);
  Scenario fast = base;
  fast.vehicle.motor_dynamics.time_constant_s = 0.4 / base.rates.inner_hz;
  fast.name += "/fast_lag";
  out.push_back(fast);
  Scenario delay_only = base;
  delay_only.vehicle.computation_delay_periods = 3;
  delay_only.name += "/delay3";
  out.push_back(delay_only);
  return out;
}

// GIVEN every built-in true-state scenario, as it is and with motor lag (on thrust, on rotor
//   speed with a speed limit, faster than half a step) and computation delays of 1-3 periods
// WHEN lanes with and without actuator dynamics run mixed in the same batches
// THEN every lane agrees with its own Simulate() to the engine's 1e-9, and a lagged, delayed
//   lane alone in a batch gives the bits it gives among the others.
TEST(Batch, LagAndDelayLanesAgreeWithScalarBesideIdealLanes) {
  std::map<std::tuple<double, double, double, int>, std::vector<Scenario>> groups;
  int actuated = 0, actuated_full = 0;
  for (const std::string& name : io::EmbeddedNames("scenarios")) {
    Scenario sc = io::ReadScenario(name);
    sc.state = StateSource::kTrue;
    sc.duration_s = std::min(sc.duration_s, 4.0);  // the actuators are checked, not the long run
    if (!BatchUnsupportedReason(sc).empty()) continue;
    std::vector<Scenario> runs = ActuatedVariants(sc);
    runs.insert(runs.begin(), sc);
    for (Scenario& v : runs) {
      EXPECT_EQ(BatchUnsupportedReason(v), "") << v.name;
      // A run that amplifies rounding differences is compared over its first 0.5 s, before the
      // amplification builds up (its own group: another duration).
      const bool sensitive = AnyMetricIllConditioned(v);
      if (sensitive) v.duration_s = 0.5;
      const auto k = std::tuple{v.duration_s, v.rates.inner_hz, v.rates.outer_hz, v.rates.substeps};
      groups[k].push_back(v);
      if (v.vehicle.computation_delay_periods > 0 || v.vehicle.motor_dynamics.time_constant_s > 0.0) {
        ++actuated;
        if (!sensitive) ++actuated_full;
      }
    }
  }
  EXPECT_GE(actuated, 40);
  EXPECT_GE(actuated_full, 20) << "most lagged and delayed runs should be compared over their full length";
  for (const auto& [key, scenarios] : groups) {
    const std::vector<SimulationResult> batch = SimulateBatch(scenarios);
    ASSERT_EQ(batch.size(), scenarios.size());
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      ExpectLaggedMetricsClose(Simulate(scenarios[i]), batch[i], scenarios[i].name);
    }
  }
  // Lane independence with actuators: each actuated lane of the largest group alone in a batch.
  const std::vector<Scenario>* largest = &groups.begin()->second;
  for (const auto& [key, scenarios] : groups) {
    if (scenarios.size() > largest->size()) largest = &scenarios;
  }
  const std::vector<SimulationResult> together = SimulateBatch(*largest);
  for (std::size_t i = 0; i < largest->size(); ++i) {
    const Scenario& v = (*largest)[i];
    if (v.vehicle.computation_delay_periods == 0 && v.vehicle.motor_dynamics.time_constant_s == 0.0) continue;
    const std::vector<Scenario> alone{v};
    testing_util::ExpectBitIdentical(SimulateBatch(alone)[0], together[i], v.name + " alone");
  }
}

// GIVEN helices and vertical circles with phases in every quadrant and of both
//   signs (negative rates, a fast yaw, a tilted circle plane)
// WHEN they run in one batch (the kernel evaluates them with its own sin/cos)
// THEN each agrees with Simulate() (libm) to the engine's 1e-9.
TEST(Batch, PeriodicReferencesAgreeWithScalarOverManyPhases) {
  std::vector<Scenario> runs;
  for (int i = 0; i < 6; ++i) {
    Scenario sc = io::ReadScenario(i % 2 == 0 ? "helix" : "circle");
    sc.duration_s = 5.0;
    if (auto* h = std::get_if<HelixTrajectory>(&sc.trajectory.impl())) {
      HelixTrajectory hh = *h;
      hh.omega_radps = (i == 2 ? -1.0 : 1.0) * (0.5 + 0.4 * i);  // up to 2.9 rad/s: phases to 14.5 rad
      hh.yaw_rate_radps = -2.5 * i;
      hh.radius_m = 0.5 + 0.2 * i;
      sc.trajectory = Trajectory(hh, "helix");
    } else {
      VerticalCircleTrajectory cc = std::get<VerticalCircleTrajectory>(sc.trajectory.impl());
      cc.omega_radps = (i == 3 ? -1.0 : 1.0) * (0.3 + 0.3 * i);
      cc.plane_azimuth_rad = 0.4 * i;
      cc.yaw_rad = -0.3 * i;
      sc.trajectory = Trajectory(cc, "circle");
    }
    sc.name += std::to_string(i);
    runs.push_back(sc);
  }
  const std::vector<SimulationResult> batch = SimulateBatch(runs);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ASSERT_FALSE(batch[i].diverged) << runs[i].name;
    ExpectMetricsClose(Simulate(runs[i]), batch[i], runs[i].name);
  }
}

// GIVEN SMC, PD and PID with the outer laws' thrust-vector bound, on runs where it binds
//   (the helix and circle start ~1 m off, a hover starts 5 m off; a tight cone on the helix
//   binds all along it), one lane with feedforward rates, one with only a tilt bound, one
//   with only a thrust bound, and unbounded lanes beside them
// WHEN they run as one batch
// THEN every lane agrees with Simulate() to the engine's 1e-9.
TEST(Batch, BoundedThrustCommandsAgreeWithScalar) {
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<Scenario> runs;
  for (int i = 0; i < 12; ++i) {
    Scenario sc = io::ReadScenario(i % 3 == 2 ? "circle" : "helix");
    sc.duration_s = 6.0;
    if (i >= 9) {
      HoverStepTrajectory h;
      sc.trajectory = Trajectory(h, "hover");
      sc.initial_state.p_WB = Vec3d(4.0, -3.0, 1.0);
    }
    const double m = sc.vehicle.mass_kg, g = sc.vehicle.gravity_mps2;
    ThrustVectorBound b;
    b.max_tilt_rad = (i == 4 ? 5.0 : 35.0) * M_PI / 180.0;
    b.max_thrust_N = 2.5 * m * g;
    if (i == 5) b.max_tilt_rad = kInf;
    if (i == 6) b.max_thrust_N = kInf;
    if (i == 7) b = ThrustVectorBound{};  // an unbounded neighbour
    ControllerGains gains = i % 3 == 0   ? ControllerGains{SmcGains{}}
                            : i % 3 == 1 ? ControllerGains{PdGains{}}
                                         : ControllerGains{PidWithAttitudeIntegral()};
    sc.gains = WithThrustBound(gains, b);
    if (i == 8) sc.rate_source = AttitudeRateSource::kFeedforward;
    sc.name += "/bounded" + std::to_string(i);
    runs.push_back(sc);
  }
  const std::vector<SimulationResult> batch = SimulateBatch(runs);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ASSERT_FALSE(batch[i].diverged) << runs[i].name;
    ExpectMetricsClose(Simulate(runs[i]), batch[i], runs[i].name);
  }
  // And the batch held the bound: no lane's thrust above its max_thrust_N (T = F_d . b3 <= |F_d|).
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const double max_N = ThrustBoundOf(runs[i].gains).max_thrust_N;
    EXPECT_LE(batch[i].metrics.inputs[0].max_abs, max_N * (1.0 + 1e-9)) << runs[i].name;
  }
}

Scenario ShortHelix(double duration_s) {
  Scenario sc = io::ReadScenario("helix");
  sc.duration_s = duration_s;
  return sc;
}

// Neighbours for the lane-independence test: varied gains and vehicles (some with products of
// inertia), and every few lanes one that diverges early (tilt, position error or rate).
Scenario Neighbour(std::size_t i, double duration_s) {
  Scenario sc = ShortHelix(duration_s);
  const double f = 0.7 + 0.05 * static_cast<double>(i % 13);
  if (i % 3 == 0) {
    auto& g = std::get<SmcGains>(sc.gains);
    g.outer.k *= f;
    g.inner.lambda *= f;
  } else if (i % 3 == 1) {
    sc.gains = PdGains{};
    std::get<PdGains>(sc.gains).kp *= f;
  } else {
    PidGains g = PidWithAttitudeIntegral();
    g.ki *= f;
    sc.gains = g;
  }
  sc.vehicle.mass_kg *= 0.9 + 0.02 * static_cast<double>(i % 7);
  // Products of inertia on every fourth lane (2 and 6 of 8): a chunk with one runs the inertia
  // products in full for all its lanes, which must not change the probe's bits.
  if (i % 4 == 2) sc.vehicle.inertia_B_kgm2 = WithProductsOfInertia(sc.vehicle.inertia_B_kgm2);
  switch (i % 5) {
    case 1:  // starts upside down: the tilt check stops it at once
      sc.initial_state.R_WB = RotX(M_PI);
      break;
    case 3:  // 30 m from the reference: the position-error check stops it
      sc.initial_state.p_WB = Vec3d(30.0, 0.0, 0.0);
      break;
    case 4:  // spinning past the rate limit
      sc.initial_state.w_WB_B = Vec3d(0.0, 0.0, 250.0);
      break;
    default:
      break;
  }
  return sc;
}

// GIVEN the same helix in lane 0 of 1, lane 5 of 8 and lane 700 of 1024,
//   among neighbours that differ (SMC, PD and PID) and diverge
// WHEN each batch runs, with an SMC+SMC probe and with a PID one
// THEN the three results are bit-identical, and the diverging neighbours say so.
class BatchLaneIndependence : public testing::TestWithParam<bool> {};

TEST_P(BatchLaneIndependence, LaneResultDoesNotDependOnItsNeighboursOrTheBatchSize) {
  const double duration_s = 1.0;  // short: 1024 lanes stay within a second of CPU
  Scenario probe = ShortHelix(duration_s);
  if (GetParam()) probe.gains = PidWithAttitudeIntegral();
  const auto batch_with_probe_at = [&](std::size_t n, std::size_t at) {
    std::vector<Scenario> v;
    for (std::size_t i = 0; i < n; ++i) v.push_back(i == at ? probe : Neighbour(i, duration_s));
    return v;
  };
  const std::vector<SimulationResult> one = SimulateBatch(batch_with_probe_at(1, 0));
  const std::vector<Scenario> eight_in = batch_with_probe_at(8, 5);
  const std::vector<SimulationResult> eight = SimulateBatch(eight_in);
  const std::vector<Scenario> many_in = batch_with_probe_at(1024, 700);
  const std::vector<SimulationResult> many = SimulateBatch(many_in);
  ASSERT_FALSE(one[0].diverged);
  testing_util::ExpectBitIdentical(one[0], eight[5], "lane 5 of 8");
  testing_util::ExpectBitIdentical(one[0], many[700], "lane 700 of 1024");
  int diverged = 0;
  for (std::size_t i = 0; i < many.size(); ++i) {
    if (i == 700) continue;
    const int kind = static_cast<int>(i % 5);
    if (kind == 1 || kind == 3 || kind == 4) {
      EXPECT_TRUE(many[i].diverged) << i;
      EXPECT_EQ(many[i].diverged_at_s, 0.0) << i;
      const char* why = kind == 1   ? "tilt past the limit"
                        : kind == 3 ? "position error past the limit"
                                    : "angular rate past the limit";
      EXPECT_EQ(many[i].divergence_reason, why) << i;
      ++diverged;
    } else {
      EXPECT_FALSE(many[i].diverged) << i;
    }
  }
  EXPECT_GT(diverged, 500);
  // A neighbour's own result is its scalar one too (a sample of both laws, one diverging).
  // (2: PID, 3: SMC stopped by the position check, 4: PD, 6: SMC, 7: PD)
  for (std::size_t i : {std::size_t{2}, std::size_t{3}, std::size_t{4}, std::size_t{6}, std::size_t{7}}) {
    ExpectMetricsClose(Simulate(eight_in[i]), eight[i], "neighbour " + std::to_string(i));
  }
}

INSTANTIATE_TEST_SUITE_P(Batch, BatchLaneIndependence, testing::Values(false, true),
                         [](const testing::TestParamInfo<bool>& p) { return p.param ? "Pid" : "Smc"; });

// GIVEN the dispatched target and the portable baseline (what a CPU without
// SSE4, AVX2 or AVX-512 runs)
// WHEN the same scenarios run on each
// THEN the results are bit-identical: the kernel is compiled without
// contraction into fused multiply-add and every lane performs the same IEEE
// operations whatever the vector width.
TEST(Batch, BaselineTargetGivesTheDispatchedResults) {
#if defined(QUADSMC_BATCH_STATIC)
  GTEST_SKIP() << "measurement build: one static target, nothing to dispatch";
#else
  std::vector<Scenario> scenarios;
  for (std::size_t i = 0; i < 11; ++i) scenarios.push_back(Neighbour(i, 2.0));
  Scenario disturbed = io::ReadScenario("helix_case2");
  disturbed.duration_s = 2.0;
  disturbed.disturbances.forces_W[0].t_start_s = 0.5;
  disturbed.disturbances.torques_B[0].t_start_s = 1.0;
  disturbed.disturbances.model_steps.push_back(ModelStep{ModelStep::Kind::kMass, 1.5, 0.3, 0.0});
  scenarios.push_back(disturbed);
  disturbed.gains = PidWithAttitudeIntegral();  // the integrals under a steady force and a torque
  scenarios.push_back(disturbed);
  const std::string dispatched_target = BatchTargetName();
  const std::vector<SimulationResult> dispatched = SimulateBatch(scenarios);

  hwy::SetSupportedTargetsForTest(HWY_STATIC_TARGET);
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());
  const std::string baseline_target = BatchTargetName();
  const std::size_t baseline_width = BatchLaneWidth();
  const std::vector<SimulationResult> baseline = SimulateBatch(scenarios);
  hwy::SetSupportedTargetsForTest(0);
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());

  EXPECT_EQ(baseline_target, hwy::TargetName(HWY_STATIC_TARGET));
  EXPECT_LE(baseline_width, 2u);
  EXPECT_EQ(BatchTargetName(), dispatched_target);
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    testing_util::ExpectBitIdentical(
        dispatched[i], baseline[i],
        "scenario " + std::to_string(i) + " " + dispatched_target + " vs " + baseline_target);
  }
#endif
}

TEST(Batch, SaysWhyAScenarioCannotJoinABatch) {
  Scenario sc = ShortHelix(1.0);
  EXPECT_EQ(BatchUnsupportedReason(sc), "");
  Scenario estimated = sc;
  estimated.state = StateSource::kEstimated;
  EXPECT_NE(BatchUnsupportedReason(estimated).find("estimated"), std::string::npos);
  Scenario dopri = sc;
  dopri.integrator = IntegratorKind::kDopri5;
  EXPECT_NE(BatchUnsupportedReason(dopri).find("dopri5"), std::string::npos);
  Scenario realistic = sc;
  realistic.vehicle = io::ReadScenario("hover_realistic").vehicle;  // lag, rotor speed, delay
  EXPECT_EQ(BatchUnsupportedReason(realistic), "");
  Scenario pid = sc;
  pid.gains = PidGains{};
  EXPECT_EQ(BatchUnsupportedReason(pid), "");
  Scenario longer = sc;
  longer.duration_s = 2.0;
  EXPECT_NE(BatchIncompatibility(sc, longer).find("duration_s"), std::string::npos);
  const std::vector<Scenario> mixed = {sc, longer};
  EXPECT_THROW(SimulateBatch(mixed), std::invalid_argument);
  const std::vector<Scenario> with_estimated = {sc, estimated};
  EXPECT_THROW(SimulateBatch(with_estimated), std::invalid_argument);
  EXPECT_TRUE(SimulateBatch(std::span<const Scenario>()).empty());
}

}  // namespace
}  // namespace quadsmc
