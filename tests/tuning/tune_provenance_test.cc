// The pipeline's provenance chain: `tune --calibration C --vehicle V` flies the
// estimated-state scenarios on the calibrated sensors and the given airframe,
// gains.yaml names both files by SHA-256, and `export` names the hashes of
// gains, calibration and vehicle and warns when it is given another calibration.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "apps/tune_command.h"
#include "quadsmc/firmware/exporter.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sha256.h"

namespace quadsmc::apps {
namespace {

namespace fs = std::filesystem;

std::string Write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p.string();
}

std::string Sha(const std::string& path) { return io::Sha256Hex(*io::InputFileBytes("", path)); }

// A short estimated-state problem: 3 s of the Section 5.2 helix on the tightly
// coupled EKF, one sensor seed each side, a few evaluations (seconds in all).
const char* kConfig = R"(schema: quadsmc.tuning/1
parameters:
  - {gain: outer.k, axes: xy, lower: 0.3, upper: 5}
training:
  trajectories: [{scenario: experiment_helix_ranges, duration_s: 3, seeds: [1]}]
validation:
  limits: {max_position_rms_last_half_m: 0.5}
  trajectories: [{scenario: experiment_helix_ranges, duration_s: 3, seeds: [7]}]
search:
  stages: [{algorithm: LN_SBPLX, max_evaluations: 4}]
report: {sensitivity: false, plots: false}
)";

// Four anchors near the scenario's 6 m x 6 m floor rectangle, with biases and
// a range noise that differ from the scenario's defaults (eq. 38's 0.018 m^2).
const char* kCalibration = R"(method: survey
anchors:
  - {id: 0, position_m: [-3.02, -2.97, 0.01], range_bias_m: 0.05}
  - {id: 1, position_m: [-2.98, 3.01, 0.0], range_bias_m: -0.02}
  - {id: 2, position_m: [3.03, 2.99, 0.02]}
  - {id: 3, position_m: [2.97, -3.02, 0.0], range_bias_m: 0.01}
range_model: {residual_sigma_m: 0.06}
imu:
  gyro_bias_radps: [0.001, -0.002, 0.0005]
  gyro_bias_sigma_radps: [0.0002, 0.0002, 0.0003]
)";

// The Table 1 airframe, 5 % heavier: a "user's vehicle".
const char* kVehicle = R"(name: users_quad
mass_kg: 2.1
arm_length_m: 0.20
inertia_kgm2: [1.25, 1.25, 2.5]
drag_Ns_per_m: [0.012, 0.012, 0.012]
yaw_moment_per_thrust_m: 0.016
gravity_mps2: 9.81
motors: {limits: false}
)";

struct Files {
  fs::path dir;
  std::string config, calibration, vehicle;
};

Files MakeFiles(const std::string& name) {
  Files f;
  f.dir = fs::temp_directory_path() / ("quadsmc_tune_provenance_" + name);
  fs::remove_all(f.dir);
  f.config = Write(f.dir / "tune.yaml", kConfig);
  f.calibration = Write(f.dir / "calibration.yaml", kCalibration);
  f.vehicle = Write(f.dir / "users_quad.yaml", kVehicle);
  return f;
}

TuneOptions Options(const Files& f) {
  TuneOptions o;
  o.config = f.config;
  o.calibration = f.calibration;
  o.vehicle = f.vehicle;
  o.out_dir = (f.dir / "tuned").string();
  o.threads = 1;
  o.progress = false;
  return o;
}

TEST(TuneProvenance, GainsNameTheirInputsAndExportChecksTheCalibration) {
  const Files f = MakeFiles("chain");
  std::ostringstream out;
  const int code = RunTune(Options(f), out, nullptr);
  // 4 evaluations may or may not beat the start: both verdicts write complete outputs.
  ASSERT_TRUE(code == kExitSuccess || code == kExitCheckFailed) << code << out.str();
  const std::string gains_path = (f.dir / "tuned" / "gains.yaml").string();

  // GIVEN gains.yaml THEN its provenance names both files by their SHA-256
  const io::GainsFile gf = io::ReadGainsFile(gains_path);
  // by file name, not the directory the user gave (the test gives absolute paths)
  ASSERT_TRUE(fs::path(f.calibration).is_absolute());
  EXPECT_EQ(gf.provenance["calibration"]["file"].as<std::string>(), "calibration.yaml");
  EXPECT_EQ(gf.provenance["calibration"]["sha256"].as<std::string>(), Sha(f.calibration));
  EXPECT_EQ(gf.provenance["calibration"]["estimated_state_trajectories"].as<int>(), 2);
  EXPECT_EQ(gf.provenance["vehicle"]["file"].as<std::string>(), "users_quad.yaml");
  EXPECT_EQ(gf.provenance["vehicle"]["sha256"].as<std::string>(), Sha(f.vehicle));
  // and the held-out scenarios it carries flew the user's vehicle on the calibrated sensors
  const YAML::Node s = gf.validation["scenarios"][0]["scenario"];
  ASSERT_TRUE(s.IsMap());
  const Scenario flown = io::ParseScenario(s, gains_path, "", "validation.scenarios[0].scenario");
  EXPECT_EQ(flown.vehicle.mass_kg, 2.1);
  ASSERT_EQ(flown.estimation.anchors.size(), 4u);
  EXPECT_EQ(flown.estimation.anchors[0].p_WA, Eigen::Vector3d(-3.02, -2.97, 0.01));
  EXPECT_EQ(flown.estimation.anchors[0].range_bias_m, 0.05);
  EXPECT_EQ(flown.estimation.anchors[2].range_bias_m, 0.0);
  EXPECT_DOUBLE_EQ(flown.estimation.uwb.noise_variance_m2, 0.06 * 0.06);
  EXPECT_DOUBLE_EQ(flown.estimation.imu.gyro.initial_bias_sigma, 0.0003);

  // WHEN exported with the same calibration and vehicle
  firmware::ExportOptions eo;
  eo.gains = gains_path;
  eo.calibration = f.calibration;
  eo.vehicle = f.vehicle;
  eo.out_dir = (f.dir / "fw").string();
  eo.force = true;  // this checks provenance, not whether 4 evaluations make flyable gains
  const firmware::ExportResult same = firmware::BuildExport(eo);
  // THEN the header names the hashes of the gains, calibration and vehicle files, and no warning
  const std::string& h = same.files.at("quadsmc_config.h");
  EXPECT_NE(h.find("gains.yaml sha256 " + Sha(gains_path)), std::string::npos) << h.substr(0, 1500);
  EXPECT_NE(h.find("calibration.yaml sha256 " + Sha(f.calibration)), std::string::npos);
  EXPECT_NE(h.find("users_quad.yaml sha256 " + Sha(f.vehicle)), std::string::npos);
  EXPECT_NE(h.find("tuned with:    vehicle users_quad.yaml sha256 " + Sha(f.vehicle) +
                   ", calibration calibration.yaml sha256 " + Sha(f.calibration)),
            std::string::npos);
  EXPECT_EQ(h.find(f.dir.string()), std::string::npos) << "the header names a directory of the user";
  EXPECT_TRUE(same.warnings.empty()) << same.warnings.front();

  // WHEN exported with another calibration (one anchor re-surveyed 1 cm away)
  std::string moved = kCalibration;
  moved.replace(moved.find("[3.03, 2.99, 0.02]"), 18, "[3.04, 2.99, 0.02]");
  eo.calibration = Write(f.dir / "calibration_new.yaml", moved);
  const firmware::ExportResult other = firmware::BuildExport(eo);
  // THEN export warns, in its result and in the header, naming both files
  ASSERT_EQ(other.warnings.size(), 1u);
  EXPECT_NE(other.warnings[0].find("calibration_new.yaml"), std::string::npos) << other.warnings[0];
  EXPECT_NE(other.warnings[0].find("not the one the gains were tuned with"), std::string::npos);
  EXPECT_NE(other.files.at("quadsmc_config.h").find("WARNING:       the calibration given, calibration_new.yaml"),
            std::string::npos);
  // and without a calibration it warns that the tuned-with one is missing
  eo.calibration.clear();
  const firmware::ExportResult none = firmware::BuildExport(eo);
  ASSERT_EQ(none.warnings.size(), 1u);
  EXPECT_NE(none.warnings[0].find("no --calibration was given"), std::string::npos);
  // and a vehicle other than the tuned one is named too
  eo.calibration = f.calibration;
  eo.vehicle = "paper_table1";
  const firmware::ExportResult veh = firmware::BuildExport(eo);
  ASSERT_EQ(veh.warnings.size(), 1u);
  EXPECT_NE(veh.warnings[0].find("the vehicle given, paper_table1"), std::string::npos);
  fs::remove_all(f.dir);
}

TEST(TuneProvenance, GainsTunedWithoutCalibrationSayNoneAndExportWarnsWhenGivenOne) {
  // GIVEN gains tuned without --calibration (the config's sensor models)
  Files f = MakeFiles("none");
  TuneOptions o = Options(f);
  o.calibration.clear();
  o.vehicle.clear();
  std::ostringstream out;
  const int code = RunTune(o, out, nullptr);
  ASSERT_TRUE(code == kExitSuccess || code == kExitCheckFailed) << code;
  const std::string gains_path = (f.dir / "tuned" / "gains.yaml").string();
  const io::GainsFile gf = io::ReadGainsFile(gains_path);
  EXPECT_EQ(gf.provenance["calibration"].as<std::string>(), "none");
  // the config's default vehicle is the built-in, hashed from its embedded text
  EXPECT_EQ(gf.provenance["vehicle"]["file"].as<std::string>(), "paper_table1");
  EXPECT_EQ(gf.provenance["vehicle"]["sha256"].as<std::string>(),
            io::Sha256Hex(*io::InputFileBytes("vehicles", "paper_table1")));
  // WHEN exported with a calibration THEN a warning says the gains were not tuned on it
  firmware::ExportOptions eo;
  eo.gains = gains_path;
  eo.calibration = f.calibration;
  eo.out_dir = (f.dir / "fw").string();
  eo.force = true;
  const firmware::ExportResult r = firmware::BuildExport(eo);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("tuned without a calibration"), std::string::npos) << r.warnings[0];
  fs::remove_all(f.dir);
}

// A bad input file: its own file:line: field, and no output folder.
void ExpectBadInput(const TuneOptions& o, const std::string& where, const std::string& field) {
  std::ostringstream out;
  try {
    RunTune(o, out, nullptr);
    ADD_FAILURE() << "accepted bad input (" << where << ")";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(where), std::string::npos) << what;
    EXPECT_NE(what.find("field '" + field + "'"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
  }
  EXPECT_FALSE(fs::exists(o.out_dir)) << where;
}

TEST(TuneProvenance, BadCalibrationOrVehicleFilesFailWithFileLineFieldAndWriteNothing) {
  const Files f = MakeFiles("bad");
  TuneOptions o = Options(f);
  // three anchors: the estimator needs four; the error points at the anchors section
  std::string three = kCalibration;
  three.erase(three.find("  - {id: 3"), three.find("range_model") - three.find("  - {id: 3"));
  o.calibration = Write(f.dir / "three.yaml", three);
  ExpectBadInput(o, "three.yaml:3:", "anchors");
  // a misspelt key is the calibration reader's error, at its line
  o.calibration = Write(f.dir / "typo.yaml", "imu:\n  gyro_bais_sigma: [0, 0, 0]\n");
  ExpectBadInput(o, "typo.yaml:2:", "imu.gyro_bais_sigma");
  // a negative sigma
  o.calibration = Write(f.dir / "neg.yaml", "range_model:\n  residual_sigma_m: -0.1\n");
  ExpectBadInput(o, "neg.yaml:2:", "range_model.residual_sigma_m");
  // a vehicle with a negative mass
  o.calibration = f.calibration;
  std::string heavy = kVehicle;
  heavy.replace(heavy.find("mass_kg: 2.1"), 12, "mass_kg: -2");
  o.vehicle = Write(f.dir / "bad_vehicle.yaml", heavy);
  ExpectBadInput(o, "bad_vehicle.yaml:2:", "mass_kg");
  // the config's own key: its line, and the calibration's message after it
  o.vehicle = f.vehicle;
  o.calibration.clear();
  o.config = Write(f.dir / "with_key.yaml", std::string(kConfig) + "calibration: missing.yaml\n");
  ExpectBadInput(o, "with_key.yaml:12:", "calibration");
  fs::remove_all(f.dir);
}

}  // namespace
}  // namespace quadsmc::apps
