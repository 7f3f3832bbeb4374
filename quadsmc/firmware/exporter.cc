#include "quadsmc/firmware/exporter.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadsmc/firmware/checksums.h"
#include "quadsmc/firmware/config_sections.h"
#include "quadsmc/firmware/config_writer.h"
#include "quadsmc/firmware/provenance_check.h"
#include "quadsmc/firmware/sil_controller.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/calibration_file.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sha256.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

#ifndef QUADSMC_VERSION
#define QUADSMC_VERSION "unknown"
#endif

namespace quadsmc::firmware {

const std::string& ControlHeaderSource() {
  static const std::string s =
#include "quadsmc/firmware/quadsmc_control_h.inc"
      ;
  return s;
}
const std::string& ControlCSource() {
  static const std::string s =
#include "quadsmc/firmware/quadsmc_control_c.inc"
      ;
  return s;
}

namespace {

namespace fs = std::filesystem;
using io::CalibrationFile;
using io::ReadCalibrationFile;

std::string ReadWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The bytes a gains argument refers to (file or built-in), for hashing.
std::string GainsBytes(const std::string& path_or_name) {
  if (io::IsRegularFile(path_or_name)) return ReadWhole(path_or_name);
  if (auto t = io::EmbeddedFile("gains", path_or_name)) return *t;
  return "";
}

// Where the estimator values come from: a file's `estimation:` section (each
// value then cites its line, or says the section leaves it at its default), or
// the EstimationSpec defaults.
struct EstimatorSource {
  EstimationSpec spec;
  std::string file;                               ///< file name as shown ("" : the defaults)
  std::string path;                               ///< the file as given (for hashing; "" when none or built-in)
  YAML::Node section{YAML::NodeType::Undefined};  ///< the estimation mapping in that file (undefined: all defaults)
  std::string prefix;                             ///< its field path
  std::string summary;                            ///< the header's one-line description

  // The 1-based line of the value at `keys` below the section; 0 when the file does not set it.
  static int LineOf(const YAML::Node& n, const std::vector<std::string>& keys, std::size_t k = 0) {
    if (!n.IsDefined() || n.IsNull()) return 0;
    if (k == keys.size()) return n.Mark().line + 1;
    return n.IsMap() ? LineOf(n[keys[k]], keys, k + 1) : 0;
  }
  std::string Of(const std::vector<std::string>& keys, const std::string& default_note) const {
    std::string dotted = prefix;
    for (const auto& k : keys) dotted += "." + k;
    if (const int line = LineOf(section, keys); line > 0) return file + ":" + std::to_string(line) + " " + dotted;
    if (!file.empty()) return "default, " + default_note + " (" + file + " leaves " + dotted + " unset)";
    return "default, " + default_note;
  }
};

YAML::Node EstimationNodeOfScenarioFile(const std::string& name) {
  try {
    const YAML::Node root = io::IsRegularFile(name) ? io::LoadYamlFile(name)
                                                      : io::LoadYamlString(*io::EmbeddedFile("scenarios", name), name);
    return root.IsMap() && root["estimation"] ? root["estimation"] : YAML::Node(YAML::NodeType::Undefined);
  } catch (const std::exception&) {
    return YAML::Node(YAML::NodeType::Undefined);
  }
}

EstimatorSource ResolveEstimator(const ExportOptions& opt, const io::GainsFile& gf, const ValidationSet& set) {
  EstimatorSource src;
  if (!opt.estimation.empty()) {
    if (!io::IsRegularFile(opt.estimation)) throw io::InputError(opt.estimation, 0, "", "no such estimation file");
    const YAML::Node root = io::LoadYamlFile(opt.estimation);
    if (root.IsMap() && root["trajectory"]) {
      // A whole scenario: read (and checked) as `simulate` would.
      src.spec = io::ReadScenario(opt.estimation).estimation;
    } else {
      io::YamlMap r(root, opt.estimation, "");
      r.GetString("name", "");
      src.spec = io::ParseEstimationSection(r.GetMap("estimation").node(), opt.estimation, "estimation");
      r.Finish();
    }
    src.section = root["estimation"];
    src.file = fs::path(opt.estimation).filename().string();
    src.path = opt.estimation;
    src.prefix = "estimation";
    src.summary = src.file + " sha256 " + Sha256Hex(ReadWhole(opt.estimation)) + " (--estimation)";
    return src;
  }
  for (std::size_t i = 0; i < set.scenarios.size(); ++i) {
    if (set.scenarios[i].state != StateSource::kEstimated) continue;
    src.spec = set.scenarios[i].estimation;
    const YAML::Node e = gf.validation["scenarios"][i];
    if (e.IsMap() && e["scenario"] && e["scenario"].IsMap()) {
      src.section = e["scenario"]["estimation"];
      src.file = fs::path(opt.gains).filename().string();
      src.prefix = "validation.scenarios[" + std::to_string(i) + "].scenario.estimation";
    } else {
      src.section = EstimationNodeOfScenarioFile(set.names[i]);
      src.file = fs::path(set.names[i]).filename().string();
      src.prefix = "estimation";
    }
    src.summary = "validation scenario '" + set.names[i] + "' (the gains file's first state: estimated scenario)";
    return src;
  }
  src.summary =
      "EstimationSpec defaults (quadsmc/core/estimation/estimation_spec.h): no --estimation and no state: estimated "
      "validation scenario";
  return src;
}

// Everything an export reads, checked, before anything is verified or rendered.
struct ExportInputs {
  io::GainsFile gains_file;
  std::optional<VehicleParams> vehicle_override;
  std::optional<CalibrationFile> calibration;
  /// The exported timing and vehicle are those every validation scenario flew
  /// (ValidationScenarios has checked that they share one timing).
  ValidationSet validation;
  quadsmc_controller_params params{};
  CascadeSettings cascade;
  EstimatorSource estimator;
};

ExportInputs ReadExportInputs(const ExportOptions& opt) {
  // Each part is read into a local and the whole is built at the end, never assigned member by member:
  // the gains file and the estimator source hold YAML nodes, and assigning a YAML::Node writes through to
  // the node it referred to (and to every node sharing it), and may throw.
  io::GainsFile gains_file = io::ReadGainsFile(opt.gains);
  std::optional<VehicleParams> vehicle_override;
  if (!opt.vehicle.empty()) vehicle_override = io::ReadVehicle(opt.vehicle);
  std::optional<CalibrationFile> calibration;
  if (!opt.calibration.empty()) calibration = ReadCalibrationFile(opt.calibration);
  ValidationSet validation = ValidationScenarios(gains_file.gains, gains_file.validation, opt.gains, vehicle_override);
  const Scenario& ref = validation.scenarios.front();
  const CascadeSettings cascade = CascadeSettingsOf(ref);
  const quadsmc_controller_params params =
      MakeControllerParams(gains_file.gains, validation.controller_vehicle, ref.rates, cascade);
  EstimatorSource estimator = ResolveEstimator(opt, gains_file, validation);
  return ExportInputs{std::move(gains_file),
                      std::move(vehicle_override),
                      std::move(calibration),
                      std::move(validation),
                      params,
                      cascade,
                      std::move(estimator)};
}

// Flies the verification; throws ExportRefused when it fails and --force is not given.
VerificationReport VerifyOrRefuse(const ExportOptions& opt, const ExportInputs& in) {
  VerificationReport report =
      VerifyGains(in.gains_file.gains, in.gains_file.validation, opt.gains, in.vehicle_override);
  if (!report.passed() && !opt.force) {
    throw ExportRefused("export refused (" + opt.gains + "): " + report.Summary() +
                        "; nothing written (use --force to export anyway)");
  }
  return report;
}

void WriteEstimatorStructDeclaration(const std::string& source_summary, ConfigWriter* w) {
  w->Line("/* Estimator parameters. Source: " + source_summary + ".");
  w->Line(" * Each value's comment says where it came from. */");
  w->Line("typedef struct {");
  w->Line("  int estimator;                 /* 0: range KF, multilateration, EKF position; 1: EKF on ranges */");
  w->Line("  int attitude_source;           /* 0: complementary filter, 1: EKF attitude */");
  w->Line("  float imu_rate_hz;");
  w->Line("  float gyro_noise_density_radps_per_sqrthz;");
  w->Line("  float gyro_bias_random_walk_radps2_per_sqrthz;");
  w->Line("  float accel_noise_density_mps2_per_sqrthz;");
  w->Line("  float accel_bias_random_walk_mps3_per_sqrthz;");
  w->Line("  float uwb_rate_hz;");
  w->Line("  float uwb_range_noise_variance_m2;");
  w->Line("  float range_kf_q_m2;             /* eq. (38) process noise per UWB step */");
  w->Line("  float range_kf_r_m2;             /* eq. (38) measurement noise */");
  w->Line("  float multilateration_range_sigma_m;");
  w->Line("  int ekf_gate_enabled;            /* 0: every update accepted (gate probability 1) */");
  w->Line("  int ekf_gate_dof;                /* 3: position update, 1: range update */");
  w->Line("  float ekf_gate_probability;");
  w->Line("  float ekf_gate_chi2;             /* NIS threshold; 0 when the gate is off */");
  w->Line("  float cf_k_p_radps;");
  w->Line("  float cf_k_i_radps2;");
  w->Line("  float cf_k_acc;");
  w->Line("  float cf_k_mag;                  /* 0 when the magnetometer is off */");
  w->Line("  float cf_accel_gate;");
  w->Line("  float cf_max_bias_radps;");
  w->Line("  float tag_offset_B_m[3];         /* UWB tag lever arm in B */");
  w->Line("} quadsmc_config_estimator_params;");
}

// A calibrated site's range residual sigma is a measurement of this installation's UWB noise:
// like the calibrated lever arm, it beats an assumed value. It feeds the three places
// the paper uses its 0.018 m^2: the range update, eq. (38)'s r and the multilateration sigma.
struct CalibratedRangeNoise {
  double sigma_m{0.0};
  std::string note;  ///< the value's source
};

std::optional<CalibratedRangeNoise> CalibratedRangeNoiseOf(const std::optional<CalibrationFile>& cal,
                                                           const std::string& calibration_path) {
  if (!cal || !cal->range_model || !cal->range_model->residual_sigma_m.has_value()) return std::nullopt;
  return CalibratedRangeNoise{
      cal->range_model->residual_sigma_m.value(),
      fs::path(calibration_path).filename().string() + " range_model.residual_sigma_m (calibrated)"};
}

// `quadsmc_config_estimator` (Section 5 of Xia et al. 2017): sensor noise and filter settings,
// each value with the file line or default it came from.
void WriteEstimatorSection(const EstimatorSource& est, const std::optional<CalibrationFile>& cal,
                           const std::string& calibration_path, ConfigWriter* w) {
  const EstimationSpec& e = est.spec;
  const estimation::ImuSpec& imu = e.imu;
  const bool ranges = e.estimator == EstimatorKind::kEkfRanges;
  const int gate_dof = ranges ? 1 : 3;
  const bool gated = e.gate_probability < 1.0;
  const std::string imu_note = "MPU6000 of Table 5 and its datasheet (quadsmc/core/estimation/imu_model.h)";
  const std::string rw_note = "assumed, not in the MPU6000 datasheet (quadsmc/core/estimation/imu_model.h)";
  const std::string spec_note = "quadsmc/core/estimation/estimation_spec.h";
  WriteEstimatorStructDeclaration(est.summary, w);
  w->Line("static const quadsmc_config_estimator_params quadsmc_config_estimator = {");
  w->Source(est.Of({"estimator"}, spec_note));
  w->Int(2, ".estimator = ", "estimator.estimator", ranges ? 1 : 0, "0 ekf_position, 1 ekf_ranges");
  w->Source(est.Of({"attitude"}, spec_note));
  w->Int(2, ".attitude_source = ", "estimator.attitude_source", e.attitude == AttitudeSource::kEkf ? 1 : 0,
         "0 complementary, 1 ekf");
  w->Source(est.Of({"sensors", "imu", "rate_hz"}, spec_note));
  w->Float(2, ".imu_rate_hz = ", "estimator.imu_rate_hz", imu.rate_hz, "Hz");
  w->Source(est.Of({"sensors", "imu", "gyro", "noise_density"}, imu_note));
  w->Float(2, ".gyro_noise_density_radps_per_sqrthz = ", "estimator.gyro_noise_density_radps_per_sqrthz",
           imu.gyro.noise_density, "rad/s/sqrt(Hz)");
  w->Source(est.Of({"sensors", "imu", "gyro", "bias_random_walk"}, rw_note));
  w->Float(2, ".gyro_bias_random_walk_radps2_per_sqrthz = ", "estimator.gyro_bias_random_walk_radps2_per_sqrthz",
           imu.gyro.bias_random_walk, "rad/s^2/sqrt(Hz)");
  w->Source(est.Of({"sensors", "imu", "accel", "noise_density"}, imu_note));
  w->Float(2, ".accel_noise_density_mps2_per_sqrthz = ", "estimator.accel_noise_density_mps2_per_sqrthz",
           imu.accel.noise_density, "m/s^2/sqrt(Hz)");
  w->Source(est.Of({"sensors", "imu", "accel", "bias_random_walk"}, rw_note));
  w->Float(2, ".accel_bias_random_walk_mps3_per_sqrthz = ", "estimator.accel_bias_random_walk_mps3_per_sqrthz",
           imu.accel.bias_random_walk, "m/s^3/sqrt(Hz)");
  w->Source(est.Of({"sensors", "uwb", "rate_hz"}, "Section 5.2's 100 Hz (" + spec_note + ")"));
  w->Float(2, ".uwb_rate_hz = ", "estimator.uwb_rate_hz", e.uwb.rate_hz, "Hz");
  const std::optional<CalibratedRangeNoise> noise = CalibratedRangeNoiseOf(cal, calibration_path);
  const double range_var = noise ? noise->sigma_m * noise->sigma_m : e.uwb.noise_variance_m2;
  w->Source(noise ? noise->note + ", squared"
                  : est.Of({"sensors", "uwb", "noise_variance_m2"}, "the paper's 0.018 m^2 (eq. 38)"));
  w->Float(2, ".uwb_range_noise_variance_m2 = ", "estimator.uwb_range_noise_variance_m2", range_var, "m^2");
  w->Source(est.Of({"range_kf", "process_variance_m2"}, "the paper's q = 1e-4 m^2 (eq. 38)"));
  w->Float(2, ".range_kf_q_m2 = ", "estimator.range_kf_q_m2", e.range_kf.process_variance_m2, "m^2");
  w->Source(noise ? noise->note + ", squared"
                  : est.Of({"range_kf", "measurement_variance_m2"}, "the paper's r = 0.018 m^2 (eq. 38)"));
  w->Float(2, ".range_kf_r_m2 = ", "estimator.range_kf_r_m2", noise ? range_var : e.range_kf.measurement_variance_m2,
           "m^2");
  w->Source(noise ? noise->note : est.Of({"multilateration_range_sigma_m"}, "sqrt(0.018) m (" + spec_note + ")"));
  w->Float(2, ".multilateration_range_sigma_m = ", "estimator.multilateration_range_sigma_m",
           noise ? noise->sigma_m : e.multilateration_range_sigma_m, "m");
  w->Source(est.Of({"gate_probability"}, spec_note));
  w->Int(2, ".ekf_gate_enabled = ", "estimator.ekf_gate_enabled", gated ? 1 : 0, "0/1");
  w->Source(est.Of({"estimator"}, spec_note));
  w->Int(2, ".ekf_gate_dof = ", "estimator.ekf_gate_dof", gate_dof, "-");
  w->Source(est.Of({"gate_probability"}, spec_note));
  w->Float(2, ".ekf_gate_probability = ", "estimator.ekf_gate_probability", e.gate_probability, "-");
  w->Source("chi-square quantile of ekf_gate_probability at ekf_gate_dof (ChiSquareGate)");
  w->Float(2, ".ekf_gate_chi2 = ", "estimator.ekf_gate_chi2", gated ? ChiSquareGate(gate_dof, e.gate_probability) : 0.0,
           "-, 0 when the gate is off");
  w->Source(est.Of({"complementary", "k_p"}, spec_note));
  w->Float(2, ".cf_k_p_radps = ", "estimator.cf_k_p_radps", e.complementary.k_p, "rad/s");
  w->Source(est.Of({"complementary", "k_i"}, spec_note));
  w->Float(2, ".cf_k_i_radps2 = ", "estimator.cf_k_i_radps2", e.complementary.k_i, "rad/s^2");
  w->Source(est.Of({"complementary", "k_acc"}, spec_note));
  w->Float(2, ".cf_k_acc = ", "estimator.cf_k_acc", e.complementary.k_acc, "-");
  w->Source(e.magnetometer.enabled ? est.Of({"complementary", "k_mag"}, spec_note)
                                   : est.Of({"sensors", "magnetometer", "enabled"}, spec_note) + ": magnetometer off");
  w->Float(2, ".cf_k_mag = ", "estimator.cf_k_mag", e.magnetometer.enabled ? e.complementary.k_mag : 0.0, "-");
  w->Source(est.Of({"complementary", "accel_gate"}, spec_note));
  w->Float(2, ".cf_accel_gate = ", "estimator.cf_accel_gate", e.complementary.accel_gate, "-, share of g");
  w->Source(est.Of({"complementary", "max_bias_radps"}, spec_note));
  w->Float(2, ".cf_max_bias_radps = ", "estimator.cf_max_bias_radps", e.complementary.max_bias_radps, "rad/s");
  if (cal && cal->range_model && cal->range_model->tag_offset_B_m) {
    // The calibrated lever arm is a measurement of this airframe; it beats any assumed one.
    w->Source(fs::path(calibration_path).filename().string() + " range_model.tag_offset_B_m (calibrated)");
    w->Floats(2, ".tag_offset_B_m = ", "estimator.tag_offset_B_m", Float3(*cal->range_model->tag_offset_B_m), "m");
  } else {
    w->Source(est.Of({"sensors", "uwb", "tag_offset_m"}, spec_note));
    w->Floats(2, ".tag_offset_B_m = ", "estimator.tag_offset_B_m", Float3(e.uwb.tag_offset_B_m), "m");
  }
  w->Line("};");
}

// A value that is not finite in float32 is bad input of the file it came from.
void RejectNonFiniteValues(const std::vector<ConfigEntry>& entries, const ExportOptions& opt,
                           const EstimatorSource& est) {
  const std::optional<ConfigEntry> bad = FirstNonFiniteEntry(entries);
  if (!bad) return;
  const std::string file = bad->path.rfind("controller.", 0) == 0  ? opt.gains
                           : bad->path.rfind("estimator.", 0) == 0 ? (est.path.empty() ? opt.gains : est.path)
                                                                   : opt.calibration;
  throw io::InputError(file, 0, bad->path, "value is not finite in float32");
}

// What the header's banner and the manifest say about the inputs.
struct Provenance {
  std::string gains_file;
  std::string gains_sha256;
  std::string calibration_file;    ///< "" when none
  std::string calibration_sha256;  ///< "" when none
  std::string vehicle;
  std::string vehicle_sha256;  ///< "" when the vehicle is not a file
  std::string estimation;
  std::string controller;
  int controller_kind{0};
};

// The exported inputs: file names, their hashes, the controller and estimator in use.
Provenance ProvenanceOf(const ExportOptions& opt, const ExportInputs& in, const VerificationReport& report) {
  Provenance p;
  p.gains_file = fs::path(opt.gains).filename().string();
  p.gains_sha256 = Sha256Hex(GainsBytes(opt.gains));
  if (in.calibration) {
    p.calibration_file = fs::path(opt.calibration).filename().string();
    p.calibration_sha256 = Sha256Hex(ReadWhole(opt.calibration));
  }
  p.vehicle_sha256 = opt.vehicle.empty() ? "" : Sha256Hex(io::InputFileBytes("vehicles", opt.vehicle).value_or(""));
  p.vehicle = opt.vehicle.empty() ? report.vehicle_source
                                  : fs::path(opt.vehicle).filename().string() + " sha256 " + p.vehicle_sha256;
  p.estimation = in.estimator.summary;
  p.controller = io::ControllerName(in.gains_file.gains);
  p.controller_kind = in.params.controller_kind;
  return p;
}

// What gains.yaml says it was tuned with, and the mismatches with the calibration and vehicle exported.
ProvenanceCheck CheckExportedTuning(const ExportOptions& opt, const ExportInputs& in, const Provenance& src) {
  return CheckTuningProvenance(in.gains_file, {opt.calibration, src.calibration_sha256},
                               {opt.vehicle, src.vehicle_sha256});
}

// quadsmc_config.h: banner, schema checks, then the rendered values.
std::string RenderConfigHeader(const Provenance& src, const ProvenanceCheck& tuning, const VerificationReport& report,
                               std::uint32_t values_crc32, const std::string& values) {
  const bool passed = report.passed();
  std::ostringstream h;
  h << "/*\n * quadsmc_config.h: written by `quadsmc export`; do not edit (re-export instead).\n"
    << " * schema:        " << kConfigSchema << " (QUADSMC_CONFIG_SCHEMA_VERSION " << kConfigSchemaVersion << ")\n"
    << " * tool:          quadsmc " << QUADSMC_VERSION << "\n"
    << " * gains:         " << src.gains_file << " sha256 " << src.gains_sha256 << "\n"
    << " * controller:    " << src.controller << " (controller_kind " << src.controller_kind << ")\n"
    << " * calibration:   "
    << (src.calibration_file.empty() ? std::string("none") : src.calibration_file + " sha256 " + src.calibration_sha256)
    << "\n"
    << " * vehicle:       " << src.vehicle << "\n"
    << " * estimation:    " << src.estimation << "\n"
    << " * tuned with:    " << tuning.tuned_with << "\n";
  for (const std::string& warning : tuning.warnings) h << " * WARNING:       " << warning << "\n";
  h << " * values crc32:  " << Hex32(values_crc32) << " (CRC-32/ISO-HDLC over the little-endian IEEE-754 binary32\n"
    << " *                bytes of every value below in order, integers as int32; see docs/export.md)\n"
    << " * verification:  " << (passed ? "" : "FORCED, FAILED: ") << report.Summary() << "\n"
    << " * Units are SI; each value's unit is in its comment. All floats are float32.\n */\n"
    << "#ifndef QUADSMC_CONFIG_H_\n#define QUADSMC_CONFIG_H_\n\n#include \"quadsmc_control.h\"\n\n"
    << "#define QUADSMC_CONFIG_SCHEMA_VERSION " << kConfigSchemaVersion << "\n"
    << "#define QUADSMC_CONFIG_CONTROLLER_KIND " << src.controller_kind
    << "  /* QUADSMC_CONTROLLER_SMC 0, _PD 1, _PID 2 */\n"
    << "#define QUADSMC_CONFIG_VALUES_CRC32 " << Hex32(values_crc32) << "\n"
    << "#define QUADSMC_CONFIG_VERIFIED " << (passed ? 1 : 0) << "  /* 0: exported with --force */\n\n"
    << "/* Compile-time schema checks (C99 has no _Static_assert: a negative array size fails). */\n"
    << "typedef char quadsmc_config_schema_matches_control_h[(QUADSMC_CONTROL_SCHEMA_VERSION == "
       "QUADSMC_CONFIG_SCHEMA_VERSION) ? 1 : -1];\n"
    << "#if defined(QUADSMC_EXPECTED_CONFIG_SCHEMA_VERSION) && \\\n"
    << "    (QUADSMC_EXPECTED_CONFIG_SCHEMA_VERSION != QUADSMC_CONFIG_SCHEMA_VERSION)\n"
    << "#error \"quadsmc_config.h: schema version differs from the one this firmware was written for\"\n#endif\n\n"
    << values << "\n#endif /* QUADSMC_CONFIG_H_ */\n";
  return h.str();
}

nlohmann::json VerificationJson(const VerificationReport& report) {
  nlohmann::json ver;
  ver["passed"] = report.passed();
  ver["forced"] = !report.passed();
  ver["summary"] = report.Summary();
  ver["tuner_verdict"] = report.tuner_verdict;
  for (const auto& s : report.scenarios) {
    ver["scenarios"].push_back({{"scenario", s.scenario},
                                {"passed", s.passed},
                                {"problems", s.problems},
                                {"position_rms_last_half_m", s.position_rms_last_half_m},
                                {"attitude_rms_last_half", s.attitude_rms_last_half},
                                {"max_tilt_rad", s.max_tilt_rad},
                                {"sil_max_position_deviation_m", s.sil.max_position_m},
                                {"sil_max_attitude_deviation_rad", s.sil.max_attitude_rad},
                                {"sil_tolerance_position_m", s.tolerance_position_m},
                                {"sil_tolerance_attitude_rad", s.tolerance_attitude_rad}});
  }
  return ver;
}

// quadsmc_manifest.json: the same values as the header, machine-readable, with the verification.
std::string RenderManifest(const Provenance& src, const ProvenanceCheck& tuning, const VerificationReport& report,
                           std::uint32_t values_crc32, const std::vector<ConfigEntry>& entries,
                           const std::vector<std::string>& absent) {
  nlohmann::json man;
  man["schema"] = kConfigSchema;
  man["schema_version"] = kConfigSchemaVersion;
  man["tool"] = std::string("quadsmc ") + QUADSMC_VERSION;
  man["controller"] = src.controller;
  man["inputs"]["gains"] = {{"file", src.gains_file}, {"sha256", src.gains_sha256}};
  if (!src.calibration_file.empty()) {
    man["inputs"]["calibration"] = {{"file", src.calibration_file}, {"sha256", src.calibration_sha256}};
  }
  man["inputs"]["vehicle"] = src.vehicle;
  man["inputs"]["estimation"] = src.estimation;
  man["inputs"]["tuned_with"] = tuning.tuned_with;
  man["warnings"] = tuning.warnings;
  char crc[16];
  std::snprintf(crc, sizeof crc, "0x%08X", values_crc32);
  man["values_crc32"] = crc;
  man["values"] = EntriesJson(entries);
  man["absent"] = absent;
  man["verification"] = VerificationJson(report);
  return man.dump(2) + "\n";
}

}  // namespace

ExportResult BuildExport(const ExportOptions& opt) {
  const ExportInputs in = ReadExportInputs(opt);
  ExportResult res;
  res.report = VerifyOrRefuse(opt, in);

  ConfigWriter w;
  const Scenario& ref = in.validation.scenarios.front();
  WriteControllerSection(in.gains_file.gains, in.params, in.validation.controller_vehicle, ref.rates, in.cascade, &w);
  const std::vector<std::string> absent = WriteCalibrationSection(in.calibration, &w);
  w.Line("");
  WriteEstimatorSection(in.estimator, in.calibration, opt.calibration, &w);
  RejectNonFiniteValues(w.entries(), opt, in.estimator);
  res.values_crc32 = ValuesCrc(w.entries());

  const Provenance src = ProvenanceOf(opt, in, res.report);
  const ProvenanceCheck tuning = CheckExportedTuning(opt, in, src);
  res.warnings = tuning.warnings;
  res.files["quadsmc_config.h"] =
      RenderConfigHeader(src, tuning, res.report, res.values_crc32, CloseArrayDeclarations(w.text()));
  res.files["quadsmc_control.h"] = ControlHeaderSource();
  res.files["quadsmc_control.c"] = ControlCSource();
  res.files["quadsmc_manifest.json"] = RenderManifest(src, tuning, res.report, res.values_crc32, w.entries(), absent);
  return res;
}

void WriteFolderAtomically(const std::string& out_dir, const std::map<std::string, std::string>& files) {
  io::WriteFolderAtomic(out_dir, files);
}

ExportResult RunExport(const ExportOptions& options) {
  ExportResult r = BuildExport(options);
  WriteFolderAtomically(options.out_dir, r.files);
  return r;
}

}  // namespace quadsmc::firmware
