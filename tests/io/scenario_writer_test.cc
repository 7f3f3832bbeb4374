// io::ScenarioToYaml: write -> read gives a scenario whose simulation is
// bit-identical to the original's, for every built-in scenario and for a
// scenario that sets every field the reader knows to a non-default value.
#include "quadsmc/io/scenario_writer.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/yaml_reader.h"
#include "tests/common/simulation_equality.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;
using testing_util::ExpectBitIdentical;

Scenario ReadBack(const std::string& text) {
  return ParseScenario(LoadYamlString(text, "roundtrip.yaml"), "roundtrip.yaml", "");
}

SimulationResult FlyLogged(const Scenario& s) {
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  return Simulate(s, o);
}

TEST(ScenarioWriter, ExactNumberReadsBackToTheSameDouble) {
  // GIVEN awkward doubles: a third, pi, a subnormal, the extremes and -0
  for (double v : {1.0 / 3.0, M_PI, 5e-324, std::numeric_limits<double>::max(), -0.0, 0.1, 1e22, -2.5e-7}) {
    // WHEN written and read with strtod (what the YAML reader does)
    const std::string s = ExactNumber(v);
    const double back = std::strtod(s.c_str(), nullptr);
    // THEN bit-identical
    EXPECT_EQ(std::memcmp(&back, &v, sizeof v), 0) << s;
  }
}

TEST(ScenarioWriter, EveryBuiltInScenarioRoundTripsToABitIdenticalSimulation) {
  const auto names = EmbeddedNames("scenarios");
  ASSERT_GE(names.size(), 12u);  // data/scenarios/: every file is covered
  for (const auto& n : names) {
    SCOPED_TRACE(n);
    const Scenario a = ReadScenario(n);
    const std::string text = ScenarioToYaml(a);
    Scenario b;
    ASSERT_NO_THROW(b = ReadBack(text)) << text;
    // Writing the read-back scenario gives the same text: nothing was lost or changed.
    EXPECT_EQ(ScenarioToYaml(b), text);
    ExpectBitIdentical(FlyLogged(a), FlyLogged(b), n);
  }
}

// A scenario that differs from the defaults in every field the reader reads.
Scenario EverythingScenario(const std::string& csv_path) {
  Scenario s;
  s.name = "everything: 'quoted' #name";
  s.vehicle.name = "odd vehicle";
  s.vehicle.mass_kg = 1.7 + 1e-15;
  s.vehicle.inertia_B_kgm2 << 0.031, 0.001, -0.0005, 0.001, 0.029, 0.0002, -0.0005, 0.0002, 0.055;
  s.vehicle.arm_length_m = 0.21;
  s.vehicle.drag_Ns_per_m = Vec3d(0.1, 0.12, 0.2);
  s.vehicle.yaw_moment_per_thrust_m = 0.017;
  s.vehicle.motor_limits_enabled = true;
  s.vehicle.motor_thrust_min_N = 0.25;
  s.vehicle.motor_thrust_max_N = 9.7;
  s.vehicle.gravity_mps2 = 9.80665;
  SmcGains g;
  g.outer.c = Vec3d(1.1, 1.2, 1.3);
  g.inner.epsilon = 0.45;
  s.gains = g;
  s.trajectory = ReadTrajectoryCsv(csv_path);
  s.duration_s = 3.0;
  s.rates = LoopRates{200.0, 1000.0, 2};
  s.rate_source = AttitudeRateSource::kFeedforward;
  s.rate_filter_time_constant_s = 0.007;
  s.propagate_attitude_reference = false;
  s.initial_state.p_WB = Vec3d(0.1, -0.2, 1.0);
  s.initial_state.v_WB_W = Vec3d(0.01, 0.0, -0.02);
  s.initial_state.R_WB = RotZ(0.3) * RotY(-0.05) * RotX(0.02);  // not exactly representable as rpy text
  s.initial_state.w_WB_B = Vec3d(0.01, -0.01, 0.1);
  s.disturbances.model_steps.push_back({ModelStep::Kind::kMass, 0.5, 0.2, 0.0});
  s.disturbances.model_steps.push_back({ModelStep::Kind::kInertia, 1.0, 0.0, -0.05});
  TimeProfile f;
  f.shape = TimeProfile::Shape::kSin;
  f.amplitude = Vec3d(0.2, -0.1, 0.05);
  f.omega_radps = 2.0 / 3.0;
  f.phase_rad = 0.1;
  f.t_start_s = 0.2;
  f.t_end_s = 2.5;
  s.disturbances.forces_W.push_back(f);
  TimeProfile t;
  t.shape = TimeProfile::Shape::kCos;
  t.amplitude = Vec3d(0.01, 0.02, -0.01);
  s.disturbances.torques_B.push_back(t);
  TimeProfile c;  // constant, open-ended
  c.amplitude = Vec3d(0.0, 0.05, 0.0);
  c.t_start_s = 1.5;
  s.disturbances.forces_W.push_back(c);
  GustSpec gust;
  gust.sigma_N = Vec3d(0.3, 0.2, 0.1);
  gust.correlation_time_s = 0.4;
  gust.t_start_s = 0.1;
  gust.t_end_s = 2.9;
  gust.seed = 0xFEDCBA9876543210ull;  // beyond int and beyond 2^53: needs the 64-bit reader
  s.disturbances.gusts_W.push_back(gust);
  s.divergence.max_tilt_rad = 1.0;  // 57.29... deg: not exact through degrees
  s.divergence.max_position_error_m = 7.5;
  s.divergence.max_angular_rate_radps = 150.0;
  s.metrics.settle_band_m = 0.07;
  s.metrics.within_band_m = 0.15;
  s.state = StateSource::kEstimated;
  EstimationSpec& e = s.estimation;
  e.seed = 0x8000000000000001ull;
  e.estimator = EstimatorKind::kEkfRanges;
  e.attitude = AttitudeSource::kEkf;
  e.imu.rate_hz = 1000.0;
  e.random_turn_on_bias = false;
  e.imu.gyro.noise_density *= 1.5;
  e.imu.gyro.bias_random_walk = 4e-5;
  e.imu.gyro.initial_bias_sigma = 0.01;
  e.imu.accel.lsb = 0.0;
  e.imu.accel.noise_density *= 0.7;
  e.uwb.rate_hz = 200.0;
  e.uwb.schedule = estimation::UwbSchedule::kRoundRobin;
  e.uwb.noise_variance_m2 = 0.01;
  e.uwb.dropout_probability = 0.05;
  e.uwb.nlos_probability = 0.02;
  e.uwb.nlos_scale_m = 0.25;
  e.uwb.nlos_shape = 2.5;
  e.uwb.tag_offset_B_m = Vec3d(0.02, 0.0, 0.05);
  e.anchors = {{0, Vec3d(-3, -3, 0), 0.05},
               {1, Vec3d(-3, 3, 0.1), -0.02},
               {7, Vec3d(3, 3, 2.5), 0.0},
               {3, Vec3d(3, -3, 0), 0.01},
               {4, Vec3d(0, 0, 3), 0.0}};
  e.magnetometer.enabled = false;
  e.magnetometer.m_W = Vec3d(0.4, 0.1, -0.9);
  e.magnetometer.noise_sigma = 0.01;
  e.range_kf.process_variance_m2 = 2e-4;
  e.range_kf.measurement_variance_m2 = 0.02;
  e.range_kf.gate_sigmas = 4.0;
  e.complementary.k_p = 0.8;
  e.complementary.k_i = 0.04;
  e.complementary.k_acc = 0.9;
  e.complementary.k_mag = 0.5;
  e.complementary.accel_gate = 0.3;
  e.complementary.max_bias_radps = 0.15;
  e.initial_sigmas = {0.06, 0.07, 0.02, 0.11, 0.03};
  e.multilateration_range_sigma_m = 0.12;
  e.gate_probability = 0.995;
  e.log_anchor_prior_sigma_m = 0.2;
  return s;
}

TEST(ScenarioWriter, EveryDisturbanceKindAndAnEstimatedStateSpecRoundTrip) {
  // GIVEN a scenario with every disturbance kind, an estimated-state spec, a CSV
  // spline trajectory and values that do not survive unit conversions
  const fs::path dir = fs::path(testing::TempDir()) / "quadsmc_scenario_writer_test";
  fs::create_directories(dir);
  const fs::path csv = dir / "path.csv";
  std::ofstream(csv) << "t,x,y,z,yaw\n0,0.1,-0.2,1,0\n1,0.3,0.1,1.2,0.25\n2,0.5,0.4,1.1,0.5\n3.5,0.2,0.6,1.0,0.3\n";
  Scenario a = EverythingScenario(csv.string());
  a.rates.outer_hz = 200.0;  // estimated state: the outer loop runs at the UWB rate
  ASSERT_EQ(ValidateScenario(a), "");
  // WHEN written and read back
  const std::string text = ScenarioToYaml(a);
  const Scenario b = ReadBack(text);
  // THEN every field is equal ...
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.vehicle.name, a.vehicle.name);
  EXPECT_EQ(b.vehicle.mass_kg, a.vehicle.mass_kg);
  EXPECT_TRUE(b.vehicle.inertia_B_kgm2 == a.vehicle.inertia_B_kgm2);
  EXPECT_TRUE(b.vehicle.drag_Ns_per_m == a.vehicle.drag_Ns_per_m);
  EXPECT_EQ(b.vehicle.motor_thrust_max_N, a.vehicle.motor_thrust_max_N);
  EXPECT_TRUE(std::get<SmcGains>(b.gains).outer.c == std::get<SmcGains>(a.gains).outer.c);
  EXPECT_TRUE(b.initial_state.R_WB == a.initial_state.R_WB);
  EXPECT_EQ(b.divergence.max_tilt_rad, 1.0);
  ASSERT_EQ(b.disturbances.gusts_W.size(), 1u);
  EXPECT_EQ(b.disturbances.gusts_W[0].seed, 0xFEDCBA9876543210ull);
  EXPECT_EQ(b.disturbances.forces_W.size(), 2u);
  EXPECT_EQ(b.disturbances.forces_W[1].t_end_s, std::numeric_limits<double>::infinity());
  EXPECT_EQ(b.estimation.seed, 0x8000000000000001ull);
  EXPECT_EQ(b.estimation.estimator, EstimatorKind::kEkfRanges);
  EXPECT_EQ(b.estimation.uwb.schedule, estimation::UwbSchedule::kRoundRobin);
  EXPECT_EQ(b.estimation.anchors.size(), 5u);
  EXPECT_EQ(b.estimation.anchors[2].id, 7);
  EXPECT_EQ(b.estimation.complementary.max_bias_radps, 0.15);
  EXPECT_EQ(b.estimation.range_kf.gate_sigmas, 4.0);
  EXPECT_EQ(ScenarioToYaml(b), text);
  // ... and the closed loop on estimated state flies bit-identically.
  const SimulationResult ra = FlyLogged(a);
  // The run must fly the whole 3 s (a run that diverges at once would compare trivially).
  EXPECT_FALSE(ra.diverged) << ra.divergence_reason << " at " << ra.diverged_at_s;
  EXPECT_EQ(ra.log.size(), 300u);  // 3 s at the 100 Hz log rate
  if (std::getenv("QUADSMC_DUMP")) std::cout << text;
  ExpectBitIdentical(ra, FlyLogged(b), "everything");
}

TEST(ScenarioWriter, GainsCanBeLeftOutAndNonFiniteValuesAreRefusedByField) {
  Scenario s = ReadScenario("helix");
  ScenarioWriteOptions o;
  o.gains = false;
  const std::string text = ScenarioToYaml(s, o);
  EXPECT_EQ(text.find("gains:"), std::string::npos);
  EXPECT_EQ(text.find("estimation:"), std::string::npos) << "default estimation on a true-state scenario is left out";
  const Scenario b = ReadBack(text);
  EXPECT_TRUE(std::get<SmcGains>(b.gains).outer.c == SmcGains{}.outer.c);  // the reader's defaults
  s.disturbances.torques_B.push_back(TimeProfile{});
  s.disturbances.torques_B.back().omega_radps = std::numeric_limits<double>::quiet_NaN();
  try {
    ScenarioToYaml(s);
    ADD_FAILURE() << "wrote a NaN";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("disturbances[0].omega_radps"), std::string::npos) << e.what();
  }
}

TEST(ScenarioWriter, InlineScenarioErrorsNameTheEnclosingField) {
  // GIVEN a scenario nested in a larger file (as in a gains file) with a bad radius
  const std::string text = R"(validation:
  scenarios:
    - name: x
      scenario:
        vehicle: {name: v, mass_kg: 2, arm_length_m: 0.2, inertia_kgm2: [1, 1, 1.5]}
        trajectory: {type: helix, radius_m: -1}
)";
  const YAML::Node root = LoadYamlString(text, "g.yaml");
  try {
    ParseScenario(root["validation"]["scenarios"][0]["scenario"], "g.yaml", "", "validation.scenarios[0].scenario");
    FAIL() << "accepted a negative radius";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 6) << e.what();
    EXPECT_EQ(e.field(), "validation.scenarios[0].scenario.trajectory.radius_m") << e.what();
  }
  // A bad inline vehicle names its field too.
  const std::string bad_vehicle = R"(vehicle: {name: v, mass_kg: -2, arm_length_m: 0.2, inertia_kgm2: [1, 1, 1.5]}
trajectory: {type: helix}
)";
  try {
    ReadBack(bad_vehicle);
    FAIL() << "accepted a negative mass";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle.mass_kg") << e.what();
  }
  // R_WB and rpy_rad together are ambiguous.
  try {
    ReadBack(
        "trajectory: {type: helix}\ninitial_state: {rpy_rad: [0, 0, 0], R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n");
    FAIL() << "accepted both";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "initial_state.rpy_rad") << e.what();
  }
}

}  // namespace
}  // namespace quadsmc::io
