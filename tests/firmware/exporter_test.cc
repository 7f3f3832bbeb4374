// quadsmc export: round trip, CRC and schema, determinism, refusals, bad inputs.
#include "quadsmc/firmware/exporter.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "quadsmc/core/estimation/estimation_spec.h"
#include "quadsmc/firmware/checksums.h"
#include "quadsmc/firmware/verification.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "tests/common/temp_root.h"

namespace quadsmc::firmware {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  return test::FreshTempDir("fw/" + name);  // removed when the test program ends
}

std::string Write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every value line of quadsmc_config.h ends with "/* <path> [unit] */"; this
// parser reads the literals back as the C compiler would (strtof), in order.
struct ParsedValue {
  std::string path;
  std::vector<float> f;
  std::vector<int> i;
};
std::vector<ParsedValue> ParseHeader(const std::string& header) {
  std::vector<ParsedValue> out;
  const std::regex line_re(R"(^\s*(?:\.\w+ = )?(.*?),?\s*/\* ([\w\.\[\]]+) \[)");
  const std::regex num_re(R"([-+]?[0-9][0-9eE\.\+\-]*f?)");
  std::istringstream in(header);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (line.find("*/") == std::string::npos || !std::regex_search(line, m, line_re)) continue;
    if (line.find("#define") != std::string::npos) continue;
    ParsedValue v;
    v.path = m[2];
    const std::string lits = m[1];
    for (auto it = std::sregex_iterator(lits.begin(), lits.end(), num_re); it != std::sregex_iterator(); ++it) {
      const std::string t = it->str();
      if (t.back() == 'f') {
        v.f.push_back(std::strtof(t.c_str(), nullptr));
      } else {
        v.i.push_back(std::atoi(t.c_str()));
      }
    }
    out.push_back(v);
  }
  return out;
}

std::uint32_t CrcOf(const std::vector<ParsedValue>& values) {
  std::string bytes;
  const auto put = [&](std::uint32_t u) {
    for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<char>((u >> (8 * k)) & 0xFFu));
  };
  for (const auto& v : values) {
    for (float f : v.f) {
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      put(u);
    }
    for (int i : v.i) put(static_cast<std::uint32_t>(i));
  }
  return Crc32(bytes);
}

std::uint32_t HeaderCrcDefine(const std::string& header) {
  std::smatch m;
  const std::regex re(R"(#define QUADSMC_CONFIG_VALUES_CRC32 0x([0-9A-F]{8})U)");
  EXPECT_TRUE(std::regex_search(header, m, re));
  return static_cast<std::uint32_t>(std::stoul(m[1], nullptr, 16));
}

const char* kCalibration = R"(# as written by quadsmc calibrate
method: survey
anchors:
  - id: 0
    position_m: [0.0, 0.0, 2.0]
    range_bias_m: 0.07
    range_bias_sigma_m: 0.004
    position_sigma_m: [0.01, 0.012, 0.02]
  - id: 3
    position_m: [4.1, 0.05, 1.95]
    position_sigma_m: [0.02, 0.02, 0.03]
imu:
  gyro_bias_radps: [0.001, -0.002, 0.0005]
  accel_bias_mps2: [0.05, -0.03, 0.12]
  accel_matrix: [[1.01, 0.002, 0], [0, 0.99, 0.001], [0, 0, 1.003]]
)";

// A tuned-like gains file: what `tune` writes (gains, provenance, validation, cost).
std::string TunedGains(const fs::path& dir, const std::string& verdict = "pass") {
  return Write(dir / "gains.yaml", R"(schema: quadsmc.gains/1
controller: smc
outer:
  c: [1.6, 1.6, 1.9]
  k: [1.4, 1.4, 1.7]
  eta: [3.9, 3.9, 4.6]
  phi: [0.12, 0.12, 0.1]
inner:
  beta: [11, 11, 8]
  lambda: [6, 6, 4]
  gamma: [0.12, 0.12, 0.1]
  phi: [0.1, 0.1, 0.1]
  epsilon: 0.5
provenance: {tool: quadsmc tune, seed: 7}
validation:
  verdict: )" + verdict + R"(
  scenarios: [helix, {scenario: rectangle, cost: 1.2}]
cost: {total: 3.1}
)");
}

TEST(Crc32, KnownVector) { EXPECT_EQ(Crc32("123456789"), 0xCBF43926u); }

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Export, PaperGainsRoundTripCrcAndManifest) {
  // GIVEN the paper's gains and a calibration
  const fs::path d = TempDir("paper");
  ExportOptions o;
  o.gains = "paper_smc";
  o.calibration = Write(d / "cal.yaml", kCalibration);
  o.out_dir = (d / "out").string();
  // WHEN exported
  const ExportResult r = RunExport(o);
  // THEN it verified, and the four files are there
  EXPECT_TRUE(r.report.passed()) << r.report.Summary();
  for (const char* f : {"quadsmc_config.h", "quadsmc_control.h", "quadsmc_control.c", "quadsmc_manifest.json"}) {
    EXPECT_TRUE(fs::is_regular_file(d / "out" / f)) << f;
  }
  const std::string header = Read(d / "out" / "quadsmc_config.h");
  const std::vector<ParsedValue> vals = ParseHeader(header);
  std::map<std::string, ParsedValue> by;
  for (const auto& v : vals) by[v.path] = v;
  // Round trip: every value equals float32(YAML value) exactly (strtof of %.9g is exact).
  const SmcGains g = std::get<SmcGains>(io::ReadGainsFile("paper_smc").gains);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(by.at("controller.outer.c_1ps").f.at(i), static_cast<float>(g.outer.c[i]));
    EXPECT_EQ(by.at("controller.outer.eta_mps2").f.at(i), static_cast<float>(g.outer.eta[i]));
    EXPECT_EQ(by.at("controller.inner.gamma_radps2").f.at(i), static_cast<float>(g.inner.gamma[i]));
  }
  EXPECT_EQ(by.at("controller.inner.epsilon").f.at(0), 0.5f);
  EXPECT_EQ(by.at("controller.vehicle.inertia_B_kgm2").f.size(), 9u);
  EXPECT_EQ(by.at("anchors[0].range_bias_m").f.at(0), 0.07f);
  EXPECT_EQ(by.at("anchors[1].id").i.at(0), 3);
  EXPECT_EQ(by.at("anchors[1].has_range_bias").i.at(0), 0);
  EXPECT_EQ(by.count("anchors[1].range_bias_m"), 0u);  // absent stays absent
  EXPECT_EQ(by.at("imu.accel_matrix").f.at(0), 1.01f);
  EXPECT_EQ(by.at("imu.accel_bias_B_mps2").f.at(2), 0.12f);
  // Absent sections are said to be absent, not zero-filled.
  EXPECT_NE(header.find("#define QUADSMC_CONFIG_HAS_IMU_GYRO_MATRIX 0"), std::string::npos);
  EXPECT_NE(header.find("imu.gyro_matrix: absent"), std::string::npos);
  EXPECT_EQ(header.find("quadsmc_config_imu_gyro_matrix"), std::string::npos);
  // CRC: recomputed from the parsed values equals the header's define and the result.
  EXPECT_EQ(CrcOf(vals), HeaderCrcDefine(header));
  EXPECT_EQ(CrcOf(vals), r.values_crc32);
  // The manifest lists the same values in the same order.
  const nlohmann::json man = nlohmann::json::parse(Read(d / "out" / "quadsmc_manifest.json"));
  ASSERT_EQ(man["values"].size(), vals.size());
  for (std::size_t k = 0; k < vals.size(); ++k) EXPECT_EQ(man["values"][k]["name"], vals[k].path);
  EXPECT_EQ(man["schema_version"], kConfigSchemaVersion);
  EXPECT_EQ(man["inputs"]["calibration"]["sha256"], Sha256Hex(kCalibration));
}

TEST(Export, PdAndPidGainsExportVerifiedWithTheirKindInTheHeader) {
  // PD has no integral action: under the default set's mass steps (helix_case1, helix_case2) it keeps
  // the 13.6 cm offset kp e_z = g dm / m, past the 0.1 m late-RMS limit, and is refused for that alone.
  {
    ExportOptions o;
    o.gains = "paper_pd";
    o.out_dir = (TempDir("pd_refused") / "out").string();
    try {
      BuildExport(o);
      FAIL() << "paper_pd passed the default scenarios";
    } catch (const ExportRefused& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find("helix_case1: late position RMS"), std::string::npos) << w;
      EXPECT_EQ(w.find("SIL"), std::string::npos) << w;
    }
  }
  // GIVEN the built-in PID gains (default scenarios), and the PD gains with scenarios without a mass step
  const fs::path dpd = TempDir("pd_gains");
  const std::string pd_file = Write(dpd / "pd.yaml", io::GainsToYaml(io::ReadGainsFile("paper_pd").gains) +
                                                         "validation:\n  scenarios: [helix, circle, rectangle]\n");
  for (const auto& [name, kind] : {std::pair{pd_file, 1}, {std::string("paper_pid"), 2}}) {
    const fs::path d = TempDir(kind == 1 ? "pd" : "pid");
    ExportOptions o;
    o.gains = name;
    o.out_dir = (d / "out").string();
    // WHEN exported
    const ExportResult r = RunExport(o);
    // THEN the C controller of that kind passed SIL verification on the default scenarios
    EXPECT_TRUE(r.report.passed()) << name << ": " << r.report.Summary();
    EXPECT_EQ(r.report.scenarios.size(), kind == 1 ? 3u : DefaultValidationScenarios().size());
    const std::string header = Read(d / "out" / "quadsmc_config.h");
    const std::vector<ParsedValue> vals = ParseHeader(header);
    std::map<std::string, ParsedValue> by;
    for (const auto& v : vals) by[v.path] = v;
    // the header names its kind, as a value (in the CRC) and as a define
    EXPECT_EQ(by.at("controller.controller_kind").i.at(0), kind);
    EXPECT_NE(header.find("#define QUADSMC_CONFIG_CONTROLLER_KIND " + std::to_string(kind)), std::string::npos);
    // its gains round-trip to float32, and the SMC struct is not written
    const ControllerGains g = io::ReadGainsFile(name).gains;
    const Vec3d kp = kind == 1 ? std::get<PdGains>(g).kp : std::get<PidGains>(g).kp;
    EXPECT_EQ(by.at("controller.geometric.kp_1ps2").f.at(2), static_cast<float>(kp[2]));
    EXPECT_EQ(by.count("controller.outer.c_1ps"), 0u);
    EXPECT_EQ(by.count("controller.geometric.ki_1ps3"), kind == 2 ? 1u : 0u);
    if (kind == 2) {
      EXPECT_EQ(by.at("controller.geometric.ki_1ps3").f.at(0), static_cast<float>(std::get<PidGains>(g).ki[0]));
    }
    EXPECT_EQ(CrcOf(vals), HeaderCrcDefine(header));
    const nlohmann::json man = nlohmann::json::parse(Read(d / "out" / "quadsmc_manifest.json"));
    EXPECT_EQ(man["controller"], kind == 1 ? "pd" : "pid");
  }
}

TEST(Export, CrcDetectsAChangedValue) {
  const fs::path d = TempDir("tamper");
  ExportOptions o;
  o.gains = "paper_smc";
  o.out_dir = (d / "out").string();
  const std::string header = BuildExport(o).files.at("quadsmc_config.h");
  std::string tampered = header;
  const auto pos = tampered.find(".epsilon = 0.5f");
  ASSERT_NE(pos, std::string::npos);
  tampered.replace(pos, std::strlen(".epsilon = 0.5f"), ".epsilon = 0.6f");
  EXPECT_EQ(CrcOf(ParseHeader(header)), HeaderCrcDefine(header));
  EXPECT_NE(CrcOf(ParseHeader(tampered)), HeaderCrcDefine(tampered));
}

TEST(Export, TunedGainsFileIsAcceptedAsItIsAndReExportIsByteIdentical) {
  const fs::path d = TempDir("tuned");
  ExportOptions o;
  o.gains = TunedGains(d);
  o.calibration = Write(d / "cal.yaml", kCalibration);
  o.out_dir = (d / "a").string();
  const ExportResult a = RunExport(o);
  ASSERT_EQ(a.report.scenarios.size(), 2u);  // validation.scenarios was read
  EXPECT_EQ(a.report.scenarios[1].scenario, "rectangle");
  o.out_dir = (d / "b").string();
  RunExport(o);
  for (const auto& [name, text] : a.files) {
    EXPECT_EQ(Read(d / "a" / name), Read(d / "b" / name)) << name;
    EXPECT_EQ(Read(d / "a" / name), text) << name;
  }
  // Re-export over an existing folder replaces it whole.
  Write(d / "a" / "stale.txt", "x");
  o.out_dir = (d / "a").string();
  RunExport(o);
  EXPECT_FALSE(fs::exists(d / "a" / "stale.txt"));
}

TEST(Export, RefusesTheTunersFailVerdictUnlessForced) {
  const fs::path d = TempDir("verdict");
  ExportOptions o;
  o.gains = TunedGains(d, "fail");
  o.out_dir = (d / "out").string();
  try {
    RunExport(o);
    ADD_FAILURE() << "expected a refusal";
  } catch (const ExportRefused& e) {
    EXPECT_NE(std::string(e.what()).find("held-out verdict is 'fail'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "out"));
  o.force = true;
  const ExportResult r = RunExport(o);
  EXPECT_NE(r.files.at("quadsmc_config.h").find("#define QUADSMC_CONFIG_VERIFIED 0"), std::string::npos);
  EXPECT_NE(r.files.at("quadsmc_config.h").find("FORCED, FAILED"), std::string::npos);
}

TEST(Export, RefusesDivergingGains) {
  // GIVEN gains with a far too weak attitude loop and a huge outer switching
  // gain: the vehicle tips over on the helix
  const fs::path d = TempDir("diverge");
  ExportOptions o;
  o.gains = Write(d / "bad.yaml", R"(schema: quadsmc.gains/1
controller: smc
outer: {c: 8, k: 8, eta: 60, phi: 0.01}
inner: {beta: 0.05, lambda: 0.05, gamma: 0.001, phi: 1.0, epsilon: 0.5}
validation: {scenarios: [helix]}
)");
  o.out_dir = (d / "out").string();
  try {
    RunExport(o);
    ADD_FAILURE() << "expected a refusal";
  } catch (const ExportRefused& e) {
    const std::string w = e.what();
    EXPECT_TRUE(w.find("diverged") != std::string::npos || w.find("exceeds") != std::string::npos) << w;
    EXPECT_NE(w.find("--force"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(d / "out"));
}

void ExpectInputError(const ExportOptions& o, const std::string& file, const std::string& needle) {
  try {
    RunExport(o);
    ADD_FAILURE() << "expected an input error";
  } catch (const io::InputError& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.find('\n'), std::string::npos) << "one line: " << w;
    EXPECT_NE(w.find(file), std::string::npos) << w;
    EXPECT_NE(w.find(needle), std::string::npos) << w;
  }
  EXPECT_FALSE(fs::exists(o.out_dir)) << "nothing written";
}

TEST(Export, BadInputsFailClearlyWithNothingWritten) {
  const fs::path d = TempDir("bad");
  ExportOptions o;
  o.out_dir = (d / "out").string();
  o.gains = (d / "missing.yaml").string();
  ExpectInputError(o, "missing.yaml", "no such file");
  o.gains = Write(d / "neg_ki.yaml", "schema: quadsmc.gains/1\ncontroller: pid\nouter: {ki: -1}\ninner: {}\n");
  ExpectInputError(o, "neg_ki.yaml:3", "outer.ki");
  o.gains = Write(d / "nan.yaml", "schema: quadsmc.gains/1\ncontroller: smc\nouter: {c: [1, .nan, 1]}\ninner: {}\n");
  ExpectInputError(o, "nan.yaml:3", "outer.c");
  o.gains = "paper_smc";
  o.calibration = Write(d / "cal_bad.yaml", "anchors:\n  - id: 0\n    position_m: [0, 0]\n");
  ExpectInputError(o, "cal_bad.yaml:3", "anchors[0].position");
  o.calibration =
      Write(d / "cal_dup.yaml", "anchors:\n  - {id: 1, position_m: [0, 0, 1]}\n  - {id: 1, position_m: [1, 0, 1]}\n");
  ExpectInputError(o, "cal_dup.yaml", "duplicate anchor id");
  o.calibration = Write(d / "cal_typo.yaml", "imu:\n  gyro_bais: [0, 0, 0]\n");
  ExpectInputError(o, "cal_typo.yaml", "gyro_bais");
}

// Two inline validation scenarios, the second with `from` replaced by `to` (once), as the tuner writes
// them into a gains file's validation section.
YAML::Node TwoScenarios(const std::string& from, const std::string& to) {
  const std::string base = R"({name: S, duration_s: 1,
  vehicle: {name: v, mass_kg: 2.0, arm_length_m: 0.2, inertia_kgm2: [1.25, 1.25, 2.5], drag_Ns_per_m: [0.012, 0.012, 0.012],
            yaw_moment_per_thrust_m: 0.016, gravity_mps2: 9.81, motors: {limits: true, thrust_min_N: 0.5, thrust_max_N: 30}},
  rates: {outer_hz: 100, inner_hz: 1000},
  attitude_reference: {rates: numerical, filter_time_constant_s: 0.02, between_updates: propagate},
  trajectory: {type: helix, radius_m: 1.0, omega_radps: 1.0, z0_m: 1.0, climb_mps: 0.2, yaw_rate_radps: 1.0}})";
  std::string other = base;
  const std::size_t at = other.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) other.replace(at, from.size(), to);
  return YAML::Load("scenarios:\n  - {name: a, scenario: " + base + "}\n  - {name: b, scenario: " + other + "}\n");
}

TEST(Export, ValidationScenariosMustShareEveryTimingAndVehicleValueOfTheController) {
  const ControllerGains gains = io::ReadGainsFile("paper_smc").gains;
  const auto refused = [&](const std::string& from, const std::string& to, const std::string& needle) {
    try {
      ValidationScenarios(gains, TwoScenarios(from, to), "g.yaml", std::nullopt);
      ADD_FAILURE() << "expected a refusal for " << from << " -> " << to;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // Every member of the C controller's timing parameters...
  const std::string timing = "differ in loop rates or attitude-reference settings";
  refused("outer_hz: 100", "outer_hz: 50", timing);
  refused("inner_hz: 1000", "inner_hz: 500", timing);
  refused("filter_time_constant_s: 0.02", "filter_time_constant_s: 0.03", timing);
  refused("rates: numerical", "rates: feedforward", timing);
  refused("between_updates: propagate", "between_updates: hold", timing);
  // ... and of its vehicle parameters tells two controllers apart.
  const std::string vehicle = "differ in vehicle";
  refused("mass_kg: 2.0", "mass_kg: 2.5", vehicle);
  refused("arm_length_m: 0.2", "arm_length_m: 0.25", vehicle);
  refused("[1.25, 1.25, 2.5]", "[1.25, 1.25, 2.4]", vehicle);
  refused("[0.012, 0.012, 0.012]", "[0.012, 0.012, 0.02]", vehicle);
  refused("yaw_moment_per_thrust_m: 0.016", "yaw_moment_per_thrust_m: 0.02", vehicle);
  refused("gravity_mps2: 9.81", "gravity_mps2: 9.8", vehicle);
  refused("limits: true", "limits: false", vehicle);
  refused("thrust_min_N: 0.5", "thrust_min_N: 0.6", vehicle);
  refused("thrust_max_N: 30", "thrust_max_N: 31", vehicle);
  // The same values are one controller, also when written differently (the comparison is of values, not
  // of bytes or text): the name of the vehicle and the scenario's own trajectory are not controller values.
  EXPECT_EQ(ValidationScenarios(gains, TwoScenarios("name: v", "name: w"), "g.yaml", std::nullopt).scenarios.size(),
            2u);
  EXPECT_NO_THROW(ValidationScenarios(gains, TwoScenarios("mass_kg: 2.0", "mass_kg: 2.000"), "g.yaml", std::nullopt));
  EXPECT_NO_THROW(ValidationScenarios(gains, TwoScenarios("radius_m: 1.0", "radius_m: 2.0"), "g.yaml", std::nullopt));
}

// The manifest's values as name -> JSON value.
std::map<std::string, nlohmann::json> ManifestValues(const std::string& manifest) {
  std::map<std::string, nlohmann::json> out;
  const nlohmann::json man = nlohmann::json::parse(manifest);  // kept alive: the loop runs over a part of it
  for (const auto& v : man["values"]) out[v["name"].get<std::string>()] = v["value"];
  return out;
}

TEST(ExportEstimator, DefaultsRoundTripToFloat32AndSayWhereTheyCameFrom) {
  // GIVEN no --estimation and no estimated-state validation scenario
  const fs::path d = TempDir("estimator_default");
  ExportOptions o;
  o.gains = "paper_smc";
  o.out_dir = (d / "out").string();
  const ExportResult r = RunExport(o);
  const std::string header = Read(d / "out" / "quadsmc_config.h");
  std::map<std::string, ParsedValue> by;
  for (const auto& v : ParseHeader(header)) by[v.path] = v;
  // THEN each estimator value is float32(EstimationSpec default) exactly (strtof of %.9g is exact)
  const EstimationSpec e;
  const std::pair<const char*, double> expected[] = {
      {"estimator.imu_rate_hz", e.imu.rate_hz},
      {"estimator.gyro_noise_density_radps_per_sqrthz", e.imu.gyro.noise_density},
      {"estimator.gyro_bias_random_walk_radps2_per_sqrthz", e.imu.gyro.bias_random_walk},
      {"estimator.accel_noise_density_mps2_per_sqrthz", e.imu.accel.noise_density},
      {"estimator.accel_bias_random_walk_mps3_per_sqrthz", e.imu.accel.bias_random_walk},
      {"estimator.uwb_rate_hz", e.uwb.rate_hz},
      {"estimator.uwb_range_noise_variance_m2", 0.018},  // the paper's value
      {"estimator.range_kf_q_m2", 1e-4},                 // eq. (38)
      {"estimator.range_kf_r_m2", 0.018},
      {"estimator.ekf_gate_probability", e.gate_probability},
      {"estimator.ekf_gate_chi2", ChiSquareGate(3, e.gate_probability)},
      {"estimator.cf_k_p_radps", e.complementary.k_p},
      {"estimator.cf_k_i_radps2", e.complementary.k_i},
      {"estimator.cf_k_mag", e.complementary.k_mag},
  };
  for (const auto& [path, v] : expected) {
    ASSERT_EQ(by.count(path), 1u) << path;
    EXPECT_EQ(by.at(path).f.at(0), static_cast<float>(v)) << path;
  }
  EXPECT_EQ(by.at("estimator.ekf_gate_dof").i.at(0), 3);
  EXPECT_EQ(by.at("estimator.tag_offset_B_m").f.size(), 3u);
  // The gate is the chi-square 99.9 % quantile for 3 dof: 16.266 (tables give 16.27).
  EXPECT_NEAR(by.at("estimator.ekf_gate_chi2").f.at(0), 16.266, 1e-3);
  // Every value names its source.
  EXPECT_NE(header.find("uwb_range_noise_variance_m2 [m^2]; from default, the paper's 0.018 m^2 (eq. 38)"),
            std::string::npos);
  EXPECT_NE(header.find("gyro_noise_density_radps_per_sqrthz [rad/s/sqrt(Hz)]; from default, MPU6000 of Table 5"),
            std::string::npos);
  // The values are in the CRC and the manifest, in header order.
  const std::vector<ParsedValue> vals = ParseHeader(header);
  EXPECT_EQ(CrcOf(vals), r.values_crc32);
  const nlohmann::json man = nlohmann::json::parse(Read(d / "out" / "quadsmc_manifest.json"));
  ASSERT_EQ(man["values"].size(), vals.size());
  for (std::size_t k = 0; k < vals.size(); ++k) EXPECT_EQ(man["values"][k]["name"], vals[k].path);
}

TEST(ExportEstimator, TheEstimationOverrideChangesExactlyItsValues) {
  const fs::path d = TempDir("estimator_override");
  ExportOptions o;
  o.gains = "paper_smc";
  o.out_dir = (d / "a").string();
  const ExportResult a = RunExport(o);
  // GIVEN an estimation file that sets three values (and the magnetometer off)
  o.estimation = Write(d / "est.yaml", R"(# only an estimation section
estimation:
  sensors:
    imu:
      gyro: {noise_density: 2.0e-4}
    magnetometer: {enabled: false}
  range_kf: {process_variance_m2: 3.0e-4}
)");
  o.out_dir = (d / "b").string();
  const ExportResult b = RunExport(o);
  const auto va = ManifestValues(a.files.at("quadsmc_manifest.json"));
  const auto vb = ManifestValues(b.files.at("quadsmc_manifest.json"));
  ASSERT_EQ(va.size(), vb.size());
  std::set<std::string> changed;
  for (const auto& [name, value] : va) {
    if (vb.at(name) != value) changed.insert(name);
  }
  // THEN exactly those values changed (k_mag: the magnetometer is off)
  EXPECT_EQ(changed, (std::set<std::string>{"estimator.gyro_noise_density_radps_per_sqrthz", "estimator.range_kf_q_m2",
                                            "estimator.cf_k_mag"}));
  EXPECT_EQ(vb.at("estimator.gyro_noise_density_radps_per_sqrthz").get<double>(), static_cast<double>(2.0e-4f));
  EXPECT_EQ(vb.at("estimator.range_kf_q_m2").get<double>(), static_cast<double>(3.0e-4f));
  EXPECT_EQ(vb.at("estimator.cf_k_mag").get<double>(), 0.0);
  const std::string h = b.files.at("quadsmc_config.h");
  EXPECT_NE(h.find("from est.yaml:5 estimation.sensors.imu.gyro.noise_density"), std::string::npos);
  EXPECT_NE(h.find("(est.yaml leaves estimation.sensors.uwb.noise_variance_m2 unset)"), std::string::npos);
  EXPECT_NE(h.find(" * estimation:    est.yaml sha256 "), std::string::npos);
  // A whole scenario file works as well: its estimation section is read.
  o.estimation = (fs::path(QUADSMC_SOURCE_DIR) / "data" / "scenarios" / "experiment_helix_smc.yaml").string();
  o.out_dir = (d / "c").string();
  const auto vc = ManifestValues(RunExport(o).files.at("quadsmc_manifest.json"));
  EXPECT_EQ(vc.at("estimator.uwb_range_noise_variance_m2"), va.at("estimator.uwb_range_noise_variance_m2"));
  // A calibrated tag lever arm beats the assumed one.
  o.estimation.clear();
  o.calibration = Write(d / "cal.yaml", "range_model:\n  tag_offset_B_m: [0.01, -0.02, 0.05]\n");
  o.out_dir = (d / "e").string();
  const ExportResult e = RunExport(o);
  EXPECT_EQ(ManifestValues(e.files.at("quadsmc_manifest.json")).at("estimator.tag_offset_B_m")[2].get<double>(),
            static_cast<double>(0.05f));
  EXPECT_NE(e.files.at("quadsmc_config.h").find("from cal.yaml range_model.tag_offset_B_m (calibrated)"),
            std::string::npos);
}

TEST(ExportEstimator, ACalibratedRangeNoiseReplacesTheAssumedOne) {
  // GIVEN the same export without and with a calibration whose range
  // residuals have a robust sigma of 8.1 cm (the real filtering2 site)
  const fs::path d = TempDir("estimator_cal_noise");
  ExportOptions o;
  o.gains = "paper_smc";
  o.out_dir = (d / "a").string();
  const auto va = ManifestValues(RunExport(o).files.at("quadsmc_manifest.json"));
  o.calibration = Write(d / "cal.yaml", "range_model:\n  residual_sigma_m: 0.081\n");
  o.out_dir = (d / "b").string();
  const ExportResult b = RunExport(o);
  const auto vb = ManifestValues(b.files.at("quadsmc_manifest.json"));
  std::set<std::string> changed;
  for (const auto& [name, value] : va) {
    if (vb.at(name) != value) changed.insert(name);
  }
  // THEN exactly the three values that stand for the UWB noise change: the
  // range update's variance, eq. (38)'s r and the multilateration sigma
  EXPECT_EQ(changed, (std::set<std::string>{"estimator.uwb_range_noise_variance_m2", "estimator.range_kf_r_m2",
                                            "estimator.multilateration_range_sigma_m"}));
  EXPECT_EQ(vb.at("estimator.uwb_range_noise_variance_m2").get<double>(), static_cast<double>(float(0.081 * 0.081)));
  EXPECT_EQ(vb.at("estimator.range_kf_r_m2").get<double>(), static_cast<double>(float(0.081 * 0.081)));
  EXPECT_EQ(vb.at("estimator.multilateration_range_sigma_m").get<double>(), static_cast<double>(0.081f));
  EXPECT_NE(b.files.at("quadsmc_config.h").find("from cal.yaml range_model.residual_sigma_m (calibrated), squared"),
            std::string::npos);
  // A non-positive sigma is a bad calibration file: file, line, field, nothing written.
  o.calibration = Write(d / "bad.yaml", "range_model:\n  residual_sigma_m: 0\n");
  o.out_dir = (d / "c").string();
  try {
    RunExport(o);
    FAIL() << "accepted a zero residual sigma";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.field(), "range_model.residual_sigma_m");
  }
  EXPECT_FALSE(fs::exists(d / "c"));
}

TEST(ExportEstimator, ABadEstimationFileFailsWithFileLineFieldAndWritesNothing) {
  const fs::path d = TempDir("estimator_bad");
  ExportOptions o;
  o.gains = "paper_smc";
  o.out_dir = (d / "out").string();
  o.estimation = Write(d / "neg.yaml", "estimation:\n  sensors:\n    imu:\n      gyro: {noise_density: -1}\n");
  ExpectInputError(o, "neg.yaml:4", "field 'estimation.sensors.imu.gyro.noise_density'");
  o.estimation = Write(d / "typo.yaml", "estimation:\n  range_kf: {procss_variance_m2: 1e-4}\n");
  ExpectInputError(o, "typo.yaml:2", "estimation.range_kf.procss_variance_m2");
  o.estimation = Write(d / "none.yaml", "name: x\n");
  ExpectInputError(o, "none.yaml", "field 'estimation'");
  o.estimation = (d / "missing.yaml").string();
  ExpectInputError(o, "missing.yaml", "no such estimation file");
}

}  // namespace
}  // namespace quadsmc::firmware
