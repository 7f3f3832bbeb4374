#include "quadsmc/io/scenario_io.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/results_io.h"
#include "tests/common/temp_root.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const fs::path dir = quadsmc::test::TempRoot() / "scenario_io";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

// Expects ReadScenario(path) to fail with a message that names file, line and field.
void ExpectScenarioError(const std::string& text, int line, const std::string& field, const std::string& reason_part) {
  const std::string path = WriteTemp("bad.yaml", text);
  try {
    ReadScenario(path);
    FAIL() << "no error for:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), path) << msg;
    EXPECT_EQ(e.line(), line) << msg;
    EXPECT_EQ(e.field(), field) << msg;
    EXPECT_NE(msg.find(reason_part), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

TEST(ScenarioIo, EveryBuiltInScenarioLoadsAndValidates) {
  const auto names = EmbeddedNames("scenarios");
  ASSERT_GE(names.size(), 7u);
  for (const auto& n : names) {
    Scenario s;
    ASSERT_NO_THROW(s = ReadScenario(n)) << n;
    EXPECT_EQ(ValidateScenario(s), "") << n;
  }
}

// A folder in the working directory that happens to bear a built-in name (a user's `helix/` output
// folder, say) is not a file to read: the built-in is meant.
TEST(ScenarioIo, AFolderNamedLikeABuiltInIsNotReadAsAFile) {
  const fs::path dir = fs::path(testing::TempDir()) / "quadsmc_scenario_io_folder_name";
  fs::remove_all(dir);
  fs::create_directories(dir / "helix");
  fs::create_directories(dir / "paper_smc");
  fs::create_directories(dir / "paper_table1");
  const fs::path before = fs::current_path();
  fs::current_path(dir);
  EXPECT_NO_THROW(ReadScenario("helix"));
  EXPECT_NO_THROW(ReadGainsFile("paper_smc"));
  EXPECT_NO_THROW(ReadVehicle("paper_table1"));
  fs::current_path(before);
}

// Found by fuzz_scenario: a quoted string with an escape of a control character made yaml-cpp's
// message, and so ours, span two lines. Every InputError is one line, whatever the file holds.
TEST(ScenarioIo, ErrorsStayOnOneLineWhateverTheFileHolds) {
  const std::string finding = std::string(QUADSMC_SOURCE_DIR) + "/tests/io/data/fuzz_scenario_control_character.yaml";
  const fs::path dir = fs::path(testing::TempDir()) / "quadsmc_scenario_io_one_line";
  fs::create_directories(dir);
  const fs::path key = dir / "key.yaml";
  std::ofstream(key) << "\"dura\\ntion_s\": 5\n";  // a key with a newline in it: an unknown key
  for (const std::string& path : {finding, key.string()}) {
    try {
      ReadScenario(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

// Found by fuzz_scenario: a vehicle name longer than the system's file-name limit (255 bytes)
// made the file lookup throw std::filesystem::filesystem_error ("File name too long"), which
// escaped the parser. Such a name is no file, so it is an unknown built-in name: one InputError
// naming the key. The same for the gains' name, looked up the same way.
TEST(ScenarioIo, ANameLongerThanAFileNameCanBeIsAnUnknownName) {
  const std::string finding = std::string(QUADSMC_SOURCE_DIR) + "/tests/io/data/fuzz_scenario_long_vehicle_name.yaml";
  const std::string long_name(300, 'x');
  const std::string vehicle = WriteTemp("long_vehicle.yaml", "vehicle: " + long_name + "\n");
  const std::string gains = WriteTemp("long_gains.yaml", "gains: " + long_name + "\n");
  for (const auto& [path, key] : {std::pair{finding, "vehicle"}, std::pair{vehicle, "vehicle"}, std::pair{gains, "gains"}}) {
    try {
      ReadScenario(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(ScenarioIo, ReadsEveryFieldItDocuments) {
  const std::string path = WriteTemp("full.yaml", R"(name: full
vehicle: quad_2kg_realistic
controller: pd
gains: {controller: pd, outer: {kp: [4, 4, 6], kd: 3}, inner: {kR: 40, kw: 12}}
duration_s: 7.5
rates: {outer_hz: 200, inner_hz: 1000, substeps: 2}
integrator: {type: dopri5, abs_tol: 1e-9, rel_tol: 1e-9}
attitude_reference: {rates: feedforward, between_updates: hold}
trajectory: {type: waypoints, smoothness: min_jerk, points: [{t_s: 0, position_m: [0, 0, 1]}, {t_s: 3, position_m: [1, 1, 2], yaw_rad: 0.5}]}
initial_state: {position_m: [0, 0, 1], rpy_rad: [0.1, 0, 0]}
disturbances:
  - {type: mass_step, t_s: 2, delta_kg: 0.3}
  - {type: torque_B, shape: cos, amplitude_Nm: [0.01, 0, 0], omega_radps: 2}
  - {type: gust_W, sigma_N: [1, 1, 0], correlation_time_s: 0.3, seed: 5}
divergence: {max_tilt_deg: 80}
metrics: {settle_band_m: 0.02}
)");
  const Scenario s = ReadScenario(path);
  EXPECT_EQ(s.name, "full");
  EXPECT_TRUE(s.vehicle.motor_limits_enabled);
  const auto& pd = std::get<PdGains>(s.gains);
  EXPECT_EQ(pd.kp, Vec3d(4, 4, 6));
  EXPECT_EQ(pd.kd, Vec3d(3, 3, 3));
  EXPECT_DOUBLE_EQ(s.duration_s, 7.5);
  EXPECT_EQ(s.rates.substeps, 2);
  EXPECT_EQ(s.integrator, IntegratorKind::kDopri5);
  EXPECT_EQ(s.rate_source, AttitudeRateSource::kFeedforward);
  EXPECT_FALSE(s.propagate_attitude_reference);
  EXPECT_EQ(s.disturbances.model_steps.size(), 1u);
  EXPECT_EQ(s.disturbances.torques_B.size(), 1u);
  EXPECT_EQ(s.disturbances.gusts_W[0].seed, 5u);
  EXPECT_NEAR(s.divergence.max_tilt_rad, 80.0 * M_PI / 180.0, 1e-15);
  EXPECT_NEAR(s.trajectory.Evaluate(3.0).yaw_rad, 0.5, 1e-15);
}

TEST(ScenarioIo, BadInputNamesFileLineAndField) {
  ExpectScenarioError("trajectory: {type: helix}\nspeed: 3\n", 2, "speed", "unknown field");
  ExpectScenarioError("trajectory: {type: helix}\nduration_s: soon\n", 2, "duration_s", "expected a decimal number");
  ExpectScenarioError("trajectory: {type: helix}\nduration_s: -4\n", 2, "duration_s", "> 0");
  ExpectScenarioError("trajectory:\n  type: spiral\n", 2, "trajectory.type", "unknown value 'spiral'");
  ExpectScenarioError("trajectory: {type: helix, radius_m: [1, 2]}\n", 1, "trajectory.radius_m", "expected a number");
  ExpectScenarioError("trajectory: {type: attitude, printed_improper: true}\n", 1, "trajectory", "not a rotation");
  ExpectScenarioError("trajectory: {type: helix}\ngains: {outer: {c: [1, 0, 1]}, inner: {}}\n", 2, "gains.outer.c", "> 0");
  ExpectScenarioError("trajectory: {type: helix}\ngains: {outer: {c: .nan}, inner: {}}\n", 2, "gains.outer.c", "number");
  ExpectScenarioError("trajectory: {type: helix}\nrates: {outer_hz: 300}\n", 2, "rates.outer_hz", "integer");
  ExpectScenarioError("trajectory: {type: helix}\ndisturbances:\n  - {type: mass_step, t_s: 1}\n", 3,
                      "disturbances[0].delta_kg", "missing");
  ExpectScenarioError("trajectory: {type: helix}\ncontroller: pd\ngains: paper_smc\n", 2, "controller", "gains are for 'smc'");
  ExpectScenarioError("trajectory: {type: helix\n", 2, "", "YAML syntax error");
}

TEST(ScenarioIo, ActuationKeysAreStrictAndNameFileLineAndField) {
  const std::string v =
      "trajectory: {type: helix}\nvehicle:\n  mass_kg: 2\n  arm_length_m: 0.2\n  inertia_kgm2: [1, 1, 1]\n";
  ExpectScenarioError(v + "  motors: {time_constant_s: -1}\n", 6, "vehicle.motors.time_constant_s", ">= 0");
  ExpectScenarioError(v + "  motors: {time_constant_s: 20}\n", 6, "vehicle.motors.time_constant_s", "[0, 10]");
  ExpectScenarioError(v + "  motors: {max_speed_radps: 1000}\n", 6, "vehicle.motors.max_speed_radps",
                      "needs thrust_coefficient");
  ExpectScenarioError(v + "  motors: {thrust_coefficient_N_per_radps2: 1e-6, max_speed_radps: 1000}\n", 6,
                      "vehicle.motors.max_speed_radps", "cannot lift");
  ExpectScenarioError(v + "  motors: {time_constant_s: 0.02, spin_up_s: 0.01}\n", 6, "vehicle.motors.spin_up_s",
                      "unknown field");
  ExpectScenarioError(v + "  computation_delay_periods: 1.5\n", 6, "vehicle.computation_delay_periods", "integer");
  ExpectScenarioError(v + "  computation_delay_periods: -1\n", 6, "vehicle.computation_delay_periods", "[0, 1000]");
  ExpectScenarioError(v + "  sensor_latency: {uwb_s: -0.01}\n", 6, "vehicle.sensor_latency.uwb_s", ">= 0");
  // 10.5 ms is not a whole number of 1 ms periods: the scenario check (it needs the rates) reports it
  // where the vehicle's map starts, line 3.
  ExpectScenarioError(v + "  sensor_latency: {uwb_s: 0.0105}\n", 3, "vehicle.sensor_latency.uwb_s",
                      "whole number of inner periods");
}

TEST(ScenarioIo, RealisticVehicleHasEveryActuationEffectOnAndThePaperVehicleNone) {
  const VehicleParams real = ReadVehicle("quad_2kg_realistic");
  EXPECT_EQ(real.motor_dynamics.time_constant_s, 0.025);
  EXPECT_EQ(real.motor_dynamics.thrust_coefficient_N_per_radps2, 8.54858e-6);
  EXPECT_EQ(real.motor_dynamics.max_speed_radps, 1071.0);
  EXPECT_EQ(real.computation_delay_periods, 1);
  EXPECT_EQ(real.sensor_latency.imu_s, 0.001);
  EXPECT_EQ(real.sensor_latency.uwb_s, 0.010);
  const VehicleParams paper = ReadVehicle("paper_table1");
  EXPECT_EQ(paper.motor_dynamics.time_constant_s, 0.0);
  EXPECT_EQ(paper.motor_dynamics.thrust_coefficient_N_per_radps2, 0.0);
  EXPECT_EQ(paper.computation_delay_periods, 0);
  EXPECT_EQ(paper.sensor_latency.uwb_s, 0.0);
}

TEST(ScenarioIo, VehicleFileErrorsNameTheVehicleFile) {
  const std::string veh = WriteTemp("neg.yaml", "mass_kg: -2\narm_length_m: 0.2\ninertia_kgm2: [1, 1, 1]\n");
  try {
    ReadVehicle(veh);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), veh);
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.field(), "mass_kg");
  }
  const std::string tri = WriteTemp("tri.yaml", "mass_kg: 2\narm_length_m: 0.2\ninertia_kgm2: [0.01, 0.01, 0.05]\n");
  EXPECT_THROW(ReadVehicle(tri), InputError);
}

TEST(ScenarioIo, TrajectoryCsvErrorsNameTheLine) {
  const std::string good = WriteTemp("traj.csv", "t,x,y,z,yaw\n0,0,0,1,0\n1,1,0,1,0\n2,1,1,1,0.5\n");
  const Trajectory t = ReadTrajectoryCsv(good);
  EXPECT_LT((t.Evaluate(1.0).p_WD - Vec3d(1, 0, 1)).norm(), 1e-12);
  const std::string bad = WriteTemp("bad.csv", "t,x,y,z,yaw\n0,0,0,1,0\n1,1,oops,1,0\n");
  try {
    ReadTrajectoryCsv(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "y");
  }
  const std::string back = WriteTemp("back.csv", "t,x,y,z,yaw\n0,0,0,1,0\n0,1,0,1,0\n");
  EXPECT_THROW(ReadTrajectoryCsv(back), InputError);
}

TEST(GainsIo, PidRoundTripsAndRejectsANegativeIntegralGain) {
  PidGains pid;
  pid.ki = Vec3d(4, 5, 0);  // 0: that axis without integral, allowed
  pid.kI_R = Vec3d(1, 2, 3);
  pid.integral_limit_mps2 = Vec3d(1.5, 2.5, 3.5);
  const std::string path = WriteTemp("pid.yaml", GainsToYaml(pid));
  const GainsFile back = ReadGainsFile(path);
  ASSERT_EQ(ControllerName(back.gains), "pid");
  EXPECT_EQ(GainsToYaml(back.gains), GainsToYaml(pid));  // 17 digits: exact
  EXPECT_EQ(std::get<PidGains>(back.gains).kI_R, pid.kI_R);
  // The built-in default parses, with its attitude integral off.
  const PidGains builtin = std::get<PidGains>(ReadGainsFile("paper_pid").gains);
  EXPECT_EQ(builtin.ki, Vec3d::Constant(10.0));
  EXPECT_EQ(builtin.kI_R, Vec3d::Zero());
  // A negative integral gain names the file, the line and the field.
  const std::string bad =
      WriteTemp("bad_pid.yaml", "schema: quadsmc.gains/1\ncontroller: pid\nouter:\n  ki: [1, -1, 1]\ninner: {}\n");
  try {
    ReadGainsFile(bad);
    FAIL() << "a negative ki was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_pid.yaml:4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outer.ki"), std::string::npos) << e.what();
  }
  // A scenario selects the PID law by name.
  const std::string sc =
      WriteTemp("pid_sc.yaml", "name: p\ncontroller: pid\ntrajectory: {type: hover, position_m: [0, 0, 1]}\n");
  EXPECT_TRUE(std::holds_alternative<PidGains>(ReadScenario(sc).gains));
}

TEST(GainsIo, RoundTripsBothControllers) {
  SmcGains smc;
  smc.outer.c = Vec3d(1.1, 1.2, 1.3);
  smc.inner.epsilon = 0.37;
  smc.inner.phi = Vec3d(0.01, 0.02, 0.03);
  PdGains pd;
  pd.kR = Vec3d(30, 31, 32);
  for (const ControllerGains& g : {ControllerGains{smc}, ControllerGains{pd}}) {
    const std::string path = WriteTemp("gains.yaml", GainsToYaml(g));
    const GainsFile back = ReadGainsFile(path);
    EXPECT_EQ(ControllerName(back.gains), ControllerName(g));
    EXPECT_EQ(GainsToYaml(back.gains), GainsToYaml(g));  // 17 digits: exact
  }
  // Built-in gains files parse.
  EXPECT_EQ(ControllerName(ReadGainsFile("paper_smc").gains), "smc");
  EXPECT_EQ(ControllerName(ReadGainsFile("paper_pd").gains), "pd");
  const std::string wrong = WriteTemp("wrong.yaml", "schema: quadsmc.gains/9\nouter: {}\ninner: {}\n");
  EXPECT_THROW(ReadGainsFile(wrong), InputError);
}

// GIVEN gains of each law with the outer thrust-vector bound, and files with a bad bound
// THEN the bound round-trips (35 degrees read back within an ulp of the radians), gains
//   without it write no bound keys, and a bad value names file, line and field.
TEST(GainsIo, ThrustBoundRoundTripsAndBadValuesNameTheField) {
  ThrustVectorBound b;
  b.max_tilt_rad = 35.0 * M_PI / 180.0;
  b.max_thrust_N = 49.05;
  for (const ControllerGains& g :
       {WithThrustBound(SmcGains{}, b), WithThrustBound(PdGains{}, b), WithThrustBound(PidGains{}, b)}) {
    const GainsFile back = ReadGainsFile(WriteTemp("bounded.yaml", GainsToYaml(g)));
    const ThrustVectorBound r = ThrustBoundOf(back.gains);
    // deg -> rad -> deg -> rad: two roundings of a product each, a few ulp at most.
    EXPECT_NEAR(r.max_tilt_rad, b.max_tilt_rad, 4e-16) << ControllerName(g);
    EXPECT_EQ(r.max_thrust_N, b.max_thrust_N) << ControllerName(g);
  }
  EXPECT_EQ(GainsToYaml(PdGains{}).find("max_t"), std::string::npos);
  EXPECT_FALSE(ThrustBoundOf(ReadGainsFile("paper_pd").gains).Active());
  for (const auto& [text, line] : {std::pair{"controller: pd\nouter:\n  kp: 3\n  max_tilt_deg: 95\ninner: {}\n", ":4"},
                                   {"controller: smc\nouter:\n  max_thrust_N: -2\ninner: {}\n", ":3"}}) {
    const std::string bad = WriteTemp("bad_bound.yaml", text);
    try {
      ReadGainsFile(bad);
      FAIL() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("bad_bound.yaml") + line), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("outer.max_t"), std::string::npos) << e.what();
    }
  }
}

TEST(ResultsIo, MetricsJsonHasTheContractKeys) {
  Scenario s = ReadScenario("helix");
  s.duration_s = 2.0;
  const nlohmann::json j = MetricsToJson(Simulate(s));
  // The metrics.json keys of docs/simulation.md (Outputs).
  EXPECT_FALSE(j.at("diverged").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("duration_s").get<double>(), 2.0);
  for (const char* axis : {"x", "y", "z"}) {
    for (const char* key : {"iae", "ise", "mae", "rms_last_half"}) EXPECT_TRUE(j["position"][axis].contains(key)) << axis << key;
  }
  for (const char* e : {"e_R1", "e_R2", "e_R3"}) {
    EXPECT_TRUE(j["attitude"][e].contains("iae"));
    EXPECT_TRUE(j["attitude"][e].contains("ise"));
  }
  for (const char* u : {"u1", "u2", "u3", "u4"}) EXPECT_TRUE(j["inputs"][u].contains("isci"));
  // IAE of x over 2 s from a 1 m initial error lies between 0 and 2 m s.
  const double iae = j["position"]["x"]["iae"].get<double>();
  EXPECT_GT(iae, 0.1);
  EXPECT_LT(iae, 2.0);
}

}  // namespace
}  // namespace quadsmc::io
