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
#include "quadsmc/firmware/sil_controller.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/calibration_file.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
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
using io::CalibratedAnchor;
using io::CalibratedImu;
using io::CalibratedRangeModel;
using io::CalibrationFile;
using io::ReadCalibrationFile;

// A float32 as a C literal that parses back to the same float ("1.35f", "1.0f", "1e-05f").
std::string FloatLiteral(float f) {
  char b[48];
  std::snprintf(b, sizeof b, "%.9g", static_cast<double>(f));
  std::string s = b;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s + "f";
}

// One exported value: its dotted path (the manifest key), float32 or int entries.
struct Entry {
  std::string path;
  std::vector<float> f;
  std::vector<int> i;
  std::string unit;
  std::string source;  ///< where the value came from ("" : said by the section)
};

// Renders header lines and records the same values, in the same order, for
// the CRC and the manifest.
class Writer {
 public:
  void Line(const std::string& s) { h_ << s << "\n"; }
  void Floats(int indent, const std::string& c_field, const std::string& path, std::vector<float> v,
              const std::string& unit, int rows = 1) {
    std::string lit;
    const int cols = static_cast<int>(v.size()) / rows;
    for (int r = 0; r < rows; ++r) {
      if (rows > 1) lit += (r ? ", {" : "{");
      for (int c = 0; c < cols; ++c) lit += (c ? ", " : "") + FloatLiteral(v[r * cols + c]);
      if (rows > 1) lit += "}";
    }
    const bool brace = v.size() > 1;
    h_ << std::string(indent, ' ') << c_field << (brace ? "{" : "") << lit << (brace ? "}" : "") << ",  /* " << path
       << " [" << unit << "]" << SourceNote() << " */\n";
    entries_.push_back(Entry{path, std::move(v), {}, unit, TakeSource()});
  }
  void Float(int indent, const std::string& c_field, const std::string& path, double v, const std::string& unit) {
    Floats(indent, c_field, path, {static_cast<float>(v)}, unit);
  }
  void Int(int indent, const std::string& c_field, const std::string& path, int v, const std::string& unit) {
    h_ << std::string(indent, ' ') << c_field << v << ",  /* " << path << " [" << unit << "]" << SourceNote()
       << " */\n";
    entries_.push_back(Entry{path, {}, {v}, unit, TakeSource()});
  }
  /// The source of the next value, written into its comment and the manifest.
  void Source(std::string s) { source_ = std::move(s); }
  std::string text() const { return h_.str(); }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::string SourceNote() const { return source_.empty() ? "" : "; from " + source_; }
  std::string TakeSource() { return std::exchange(source_, std::string()); }
  std::ostringstream h_;
  std::vector<Entry> entries_;
  std::string source_;
};

std::vector<float> F3(const Vec3d& v) {
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}
std::vector<float> F33(const Mat3d& m) {
  std::vector<float> out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.push_back(static_cast<float>(m(r, c)));
  }
  return out;
}

std::uint32_t ValuesCrc(const std::vector<Entry>& entries) {
  std::string bytes;
  const auto put = [&](std::uint32_t u) {
    for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<char>((u >> (8 * k)) & 0xFFu));
  };
  for (const Entry& e : entries) {
    for (float f : e.f) {
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      put(u);
    }
    for (int i : e.i) put(static_cast<std::uint32_t>(i));
  }
  return Crc32(bytes);
}

std::string ReadWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The bytes a gains argument refers to (file or built-in), for hashing.
std::string GainsBytes(const std::string& path_or_name) {
  if (fs::is_regular_file(path_or_name)) return ReadWhole(path_or_name);
  if (auto t = io::EmbeddedFile("gains", path_or_name)) return *t;
  return "";
}

std::string Hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08XU", v);
  return b;
}

nlohmann::json EntriesJson(const std::vector<Entry>& entries) {
  nlohmann::json arr = nlohmann::json::array();
  for (const Entry& e : entries) {
    nlohmann::json v;
    if (!e.i.empty()) {
      v = e.i.size() == 1 ? nlohmann::json(e.i[0]) : nlohmann::json(e.i);
    } else {
      std::vector<double> d(e.f.begin(), e.f.end());
      v = d.size() == 1 ? nlohmann::json(d[0]) : nlohmann::json(d);
    }
    nlohmann::json j = {{"name", e.path}, {"value", v}, {"unit", e.unit}};
    if (!e.source.empty()) j["source"] = e.source;
    arr.push_back(j);
  }
  return arr;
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
    const YAML::Node root = fs::is_regular_file(name) ? io::LoadYamlFile(name)
                                                      : io::LoadYamlString(*io::EmbeddedFile("scenarios", name), name);
    return root.IsMap() && root["estimation"] ? root["estimation"] : YAML::Node(YAML::NodeType::Undefined);
  } catch (const std::exception&) {
    return YAML::Node(YAML::NodeType::Undefined);
  }
}

EstimatorSource ResolveEstimator(const ExportOptions& opt, const io::GainsFile& gf, const ValidationSet& set) {
  EstimatorSource src;
  if (!opt.estimation.empty()) {
    if (!fs::is_regular_file(opt.estimation)) throw io::InputError(opt.estimation, 0, "", "no such estimation file");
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
      "EstimationSpec defaults (quadsmc/core/estimation/estimation_spec.h): no --estimation and no state: estimated validation scenario";
  return src;
}

}  // namespace

ExportResult BuildExport(const ExportOptions& opt) {
  // --- inputs -----------------------------------------------------------------
  const io::GainsFile gf = io::ReadGainsFile(opt.gains);
  const ControllerGains& gains = gf.gains;
  std::optional<VehicleParams> vehicle_override;
  if (!opt.vehicle.empty()) vehicle_override = io::ReadVehicle(opt.vehicle);
  std::optional<CalibrationFile> cal;
  if (!opt.calibration.empty()) cal = ReadCalibrationFile(opt.calibration);

  // The exported timing and vehicle are those every validation scenario flew
  // (ValidationScenarios has checked that they share one timing).
  const ValidationSet set = ValidationScenarios(gains, gf.validation, opt.gains, vehicle_override);
  const Scenario& ref = set.scenarios.front();
  const VehicleParams& veh = set.controller_vehicle;
  const quadsmc_controller_params p = MakeControllerParams(gains, veh, ref.rates, CascadeSettingsOf(ref));
  const CascadeSettings cs = CascadeSettingsOf(ref);
  const EstimatorSource est = ResolveEstimator(opt, gf, set);

  // --- verification -------------------------------------------------------------
  ExportResult res;
  res.report = VerifyGains(gains, gf.validation, opt.gains, vehicle_override);
  const bool passed = res.report.passed();
  if (!passed && !opt.force) {
    throw ExportRefused("export refused (" + opt.gains + "): " + res.report.Summary() +
                        "; nothing written (use --force to export anyway)");
  }

  // --- values -------------------------------------------------------------------
  Writer w;
  w.Line("static const quadsmc_controller_params quadsmc_config_controller = {");
  // One schema for every kind: controller_kind says which gain struct the C code reads;
  // the other is left out (zero) of the initialiser.
  w.Int(2, ".controller_kind = ", "controller.controller_kind", p.controller_kind, "0 smc, 1 pd, 2 pid");
  if (const auto* smc = std::get_if<SmcGains>(&gains)) {
    w.Line("  .outer = {");
    w.Floats(4, ".c_1ps = ", "controller.outer.c_1ps", F3(smc->outer.c), "1/s");
    w.Floats(4, ".k_1ps = ", "controller.outer.k_1ps", F3(smc->outer.k), "1/s");
    w.Floats(4, ".eta_mps2 = ", "controller.outer.eta_mps2", F3(smc->outer.eta), "m/s^2");
    w.Floats(4, ".phi_mps = ", "controller.outer.phi_mps", F3(smc->outer.phi), "m/s");
    w.Line("  },");
    w.Line("  .inner = {");
    w.Floats(4, ".beta_1ps = ", "controller.inner.beta_1ps", F3(smc->inner.beta), "1/s");
    w.Floats(4, ".lambda_1ps = ", "controller.inner.lambda_1ps", F3(smc->inner.lambda), "1/s");
    w.Floats(4, ".gamma_radps2 = ", "controller.inner.gamma_radps2", F3(smc->inner.gamma), "rad/s^2");
    w.Floats(4, ".phi_radps = ", "controller.inner.phi_radps", F3(smc->inner.phi), "rad/s");
    w.Float(4, ".epsilon = ", "controller.inner.epsilon", smc->inner.epsilon, "-");
    w.Line("  },");
  } else {
    const quadsmc_geometric_gains& g = p.geometric;
    const auto f3 = [](const float v[3]) { return std::vector<float>{v[0], v[1], v[2]}; };
    const bool pid = std::holds_alternative<PidGains>(gains);
    w.Line("  .geometric = {");
    w.Floats(4, ".kp_1ps2 = ", "controller.geometric.kp_1ps2", f3(g.kp_1ps2), "1/s^2");
    w.Floats(4, ".kd_1ps = ", "controller.geometric.kd_1ps", f3(g.kd_1ps), "1/s");
    if (pid) {
      w.Floats(4, ".ki_1ps3 = ", "controller.geometric.ki_1ps3", f3(g.ki_1ps3), "1/s^3, 0: off");
      w.Floats(4, ".integral_limit_mps2 = ", "controller.geometric.integral_limit_mps2", f3(g.integral_limit_mps2),
               "m/s^2, |ki i_x| bound");
    }
    w.Floats(4, ".kR_1ps2 = ", "controller.geometric.kR_1ps2", f3(g.kR_1ps2), "1/s^2");
    w.Floats(4, ".kw_1ps = ", "controller.geometric.kw_1ps", f3(g.kw_1ps), "1/s");
    if (pid) {
      w.Floats(4, ".kI_1ps3 = ", "controller.geometric.kI_1ps3", f3(g.kI_1ps3), "1/s^3, 0: off");
      w.Floats(4, ".integral_limit_radps2 = ", "controller.geometric.integral_limit_radps2",
               f3(g.integral_limit_radps2), "rad/s^2, |kI i_R| bound");
    }
    w.Line("  },");
  }
  w.Line("  .vehicle = {");
  w.Float(4, ".mass_kg = ", "controller.vehicle.mass_kg", veh.mass_kg, "kg");
  w.Floats(4, ".inertia_B_kgm2 = ", "controller.vehicle.inertia_B_kgm2", F33(veh.inertia_B_kgm2), "kg m^2, row-major",
           3);
  w.Floats(4, ".drag_Ns_per_m = ", "controller.vehicle.drag_Ns_per_m", F3(veh.drag_Ns_per_m), "N s/m");
  w.Float(4, ".gravity_mps2 = ", "controller.vehicle.gravity_mps2", veh.gravity_mps2, "m/s^2");
  w.Float(4, ".arm_length_m = ", "controller.vehicle.arm_length_m", veh.arm_length_m, "m");
  w.Float(4, ".yaw_moment_per_thrust_m = ", "controller.vehicle.yaw_moment_per_thrust_m", veh.yaw_moment_per_thrust_m,
          "m");
  w.Int(4, ".motor_limits_enabled = ", "controller.vehicle.motor_limits_enabled", p.vehicle.motor_limits_enabled,
        "0/1");
  w.Float(4, ".motor_thrust_min_N = ", "controller.vehicle.motor_thrust_min_N", p.vehicle.motor_thrust_min_N,
          "N, 0 when limits are off");
  w.Float(4, ".motor_thrust_max_N = ", "controller.vehicle.motor_thrust_max_N", p.vehicle.motor_thrust_max_N,
          "N, 0 when limits are off");
  w.Line("  },");
  w.Line("  .timing = {");
  w.Float(4, ".outer_rate_hz = ", "controller.timing.outer_rate_hz", ref.rates.outer_hz, "Hz");
  w.Float(4, ".inner_rate_hz = ", "controller.timing.inner_rate_hz", ref.rates.inner_hz, "Hz");
  w.Float(4, ".rate_filter_time_constant_s = ", "controller.timing.rate_filter_time_constant_s",
          cs.rate_filter_time_constant_s, "s");
  w.Int(4, ".rate_source = ", "controller.timing.rate_source", p.timing.rate_source, "0 numerical, 1 feedforward");
  w.Int(4, ".propagate_attitude_reference = ", "controller.timing.propagate_attitude_reference",
        p.timing.propagate_attitude_reference, "0/1");
  w.Line("  },");
  w.Line("};");
  w.Line("");

  std::vector<std::string> absent;
  const auto note_absent = [&](const std::string& what, const std::string& why) {
    absent.push_back(what);
    w.Line("/* " + what + ": absent (" + why + "); no values are written for it. */");
    w.Line("#define QUADSMC_CONFIG_HAS_" + [&] {
      std::string m;
      for (char ch : what) m += (ch == '.' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch))));
      return m;
    }() + " 0");
  };
  const auto has = [&](const std::string& macro) { w.Line("#define QUADSMC_CONFIG_HAS_" + macro + " 1"); };

  if (!cal) {
    note_absent("calibration", "no --calibration given");
  } else {
    if (cal->anchors.empty()) {
      note_absent("anchors", "not in the calibration file");
    } else {
      has("ANCHORS");
      w.Line("#define QUADSMC_CONFIG_ANCHOR_COUNT " + std::to_string(cal->anchors.size()));
      w.Line("typedef struct {");
      w.Line("  int id;");
      w.Line("  float position_W_m[3];        /* anchor position in W [m] */");
      w.Line("  int has_range_bias;           /* 0: not estimated; range_bias_m is then not a value */");
      w.Line("  float range_bias_m;           /* measured range = true distance + bias [m] */");
      w.Line("  int has_position_sigma;       /* 0: not in the calibration file */");
      w.Line("  float position_sigma_m[3];    /* 1-sigma per axis [m] (estimator noise) */");
      w.Line("  int has_range_bias_sigma;");
      w.Line("  float range_bias_sigma_m;     /* 1-sigma [m] (estimator noise) */");
      w.Line("} quadsmc_config_anchor;");
      w.Line("static const quadsmc_config_anchor quadsmc_config_anchors[QUADSMC_CONFIG_ANCHOR_COUNT] = {");
      for (std::size_t i = 0; i < cal->anchors.size(); ++i) {
        const CalibratedAnchor& a = cal->anchors[i];
        const std::string pre = "anchors[" + std::to_string(i) + "].";
        w.Line("  {");
        w.Int(4, ".id = ", pre + "id", a.id, "-");
        w.Floats(4, ".position_W_m = ", pre + "position_W_m", F3(a.p_WA_m), "m");
        w.Int(4, ".has_range_bias = ", pre + "has_range_bias", a.range_bias_m ? 1 : 0, "0/1");
        if (a.range_bias_m) w.Float(4, ".range_bias_m = ", pre + "range_bias_m", *a.range_bias_m, "m");
        w.Int(4, ".has_position_sigma = ", pre + "has_position_sigma", a.position_sigma_m ? 1 : 0, "0/1");
        if (a.position_sigma_m)
          w.Floats(4, ".position_sigma_m = ", pre + "position_sigma_m", F3(*a.position_sigma_m), "m");
        w.Int(4, ".has_range_bias_sigma = ", pre + "has_range_bias_sigma", a.range_bias_sigma_m ? 1 : 0, "0/1");
        if (a.range_bias_sigma_m) {
          w.Float(4, ".range_bias_sigma_m = ", pre + "range_bias_sigma_m", *a.range_bias_sigma_m, "m");
        }
        w.Line("  },");
      }
      w.Line("};");
    }
    w.Line("");
    if (!cal->range_model) {
      note_absent("range_model", "not in the calibration file");
    } else {
      const CalibratedRangeModel& r = *cal->range_model;
      const auto scalar = [&](const char* name, const std::optional<double>& v, const char* unit) {
        if (!v) return note_absent(std::string("range_model.") + name, "not in the calibration file");
        std::string m = std::string("RANGE_MODEL_") + name;
        for (auto& ch : m) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        has(m);
        w.Line(std::string("static const float quadsmc_config_range_model_") + name + "[1] = {");
        w.Float(2, "", std::string("range_model.") + name, *v, unit);
        w.Line("};");
      };
      const auto vec = [&](const char* name, const std::optional<Vec3d>& v, const char* unit) {
        if (!v) return note_absent(std::string("range_model.") + name, "not in the calibration file");
        std::string m = std::string("RANGE_MODEL_") + name;
        for (auto& ch : m) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        has(m);
        w.Line(std::string("static const float quadsmc_config_range_model_") + name + "[3] =");
        w.Floats(2, "", std::string("range_model.") + name, F3(*v), unit);
      };
      scalar("scale", r.scale, "-, rho = (1 + scale) |p_WA - p_WT| + bias");
      scalar("scale_sigma", r.scale_sigma, "-");
      vec("tag_offset_B_m", r.tag_offset_B_m, "m, tag lever arm in B");
      vec("tag_offset_sigma_m", r.tag_offset_sigma_m, "m");
    }
    w.Line("");
    if (!cal->imu) {
      note_absent("imu", "not in the calibration file");
    } else {
      const CalibratedImu& m = *cal->imu;
      const auto vec = [&](const std::string& name, const std::optional<Vec3d>& v, const char* unit) {
        if (!v) return note_absent("imu." + name, "not in the calibration file");
        std::string mac = "IMU_" + name;
        for (auto& ch : mac) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        has(mac);
        w.Line("static const float quadsmc_config_imu_" + name + "[3] =");
        w.Floats(2, "", "imu." + name, F3(*v), unit);
      };
      const auto mat = [&](const std::string& name, const std::optional<Mat3d>& v) {
        if (!v) return note_absent("imu." + name, "not in the calibration file: the identity was assumed");
        std::string mac = "IMU_" + name;
        for (auto& ch : mac) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        has(mac);
        w.Line("static const float quadsmc_config_imu_" + name + "[3][3] =");
        w.Floats(2, "", "imu." + name, F33(*v), "-, calibrated = matrix (measured - bias), row-major", 3);
      };
      vec("gyro_bias_B_radps", m.gyro_bias_B_radps, "rad/s");
      vec("gyro_bias_sigma_radps", m.gyro_bias_sigma_radps, "rad/s, 1-sigma (estimator noise)");
      vec("accel_bias_B_mps2", m.accel_bias_B_mps2, "m/s^2");
      vec("accel_bias_sigma_mps2", m.accel_bias_sigma_mps2, "m/s^2, 1-sigma (estimator noise)");
      mat("accel_matrix", m.accel_matrix);
      mat("gyro_matrix", m.gyro_matrix);
    }
  }
  w.Line("");
  {
    // Estimator (Section 5 of Xia et al. 2017): sensor noise and filter settings.
    const EstimationSpec& e = est.spec;
    const estimation::ImuSpec& imu = e.imu;
    const bool ranges = e.estimator == EstimatorKind::kEkfRanges;
    const int gate_dof = ranges ? 1 : 3;
    const bool gated = e.gate_probability < 1.0;
    const std::string imu_note = "MPU6000 of Table 5 and its datasheet (quadsmc/core/estimation/imu_model.h)";
    const std::string rw_note = "assumed, not in the MPU6000 datasheet (quadsmc/core/estimation/imu_model.h)";
    const std::string spec_note = "quadsmc/core/estimation/estimation_spec.h";
    w.Line("/* Estimator parameters. Source: " + est.summary + ".");
    w.Line(" * Each value's comment says where it came from. */");
    w.Line("typedef struct {");
    w.Line("  int estimator;                 /* 0: range KF, multilateration, EKF position; 1: EKF on ranges */");
    w.Line("  int attitude_source;           /* 0: complementary filter, 1: EKF attitude */");
    w.Line("  float imu_rate_hz;");
    w.Line("  float gyro_noise_density_radps_per_sqrthz;");
    w.Line("  float gyro_bias_random_walk_radps2_per_sqrthz;");
    w.Line("  float accel_noise_density_mps2_per_sqrthz;");
    w.Line("  float accel_bias_random_walk_mps3_per_sqrthz;");
    w.Line("  float uwb_rate_hz;");
    w.Line("  float uwb_range_noise_variance_m2;");
    w.Line("  float range_kf_q_m2;             /* eq. (38) process noise per UWB step */");
    w.Line("  float range_kf_r_m2;             /* eq. (38) measurement noise */");
    w.Line("  float multilateration_range_sigma_m;");
    w.Line("  int ekf_gate_enabled;            /* 0: every update accepted (gate probability 1) */");
    w.Line("  int ekf_gate_dof;                /* 3: position update, 1: range update */");
    w.Line("  float ekf_gate_probability;");
    w.Line("  float ekf_gate_chi2;             /* NIS threshold; 0 when the gate is off */");
    w.Line("  float cf_k_p_radps;");
    w.Line("  float cf_k_i_radps2;");
    w.Line("  float cf_k_acc;");
    w.Line("  float cf_k_mag;                  /* 0 when the magnetometer is off */");
    w.Line("  float cf_accel_gate;");
    w.Line("  float cf_max_bias_radps;");
    w.Line("  float tag_offset_B_m[3];         /* UWB tag lever arm in B */");
    w.Line("} quadsmc_config_estimator_params;");
    w.Line("static const quadsmc_config_estimator_params quadsmc_config_estimator = {");
    w.Source(est.Of({"estimator"}, spec_note));
    w.Int(2, ".estimator = ", "estimator.estimator", ranges ? 1 : 0, "0 ekf_position, 1 ekf_ranges");
    w.Source(est.Of({"attitude"}, spec_note));
    w.Int(2, ".attitude_source = ", "estimator.attitude_source", e.attitude == AttitudeSource::kEkf ? 1 : 0,
          "0 complementary, 1 ekf");
    w.Source(est.Of({"sensors", "imu", "rate_hz"}, spec_note));
    w.Float(2, ".imu_rate_hz = ", "estimator.imu_rate_hz", imu.rate_hz, "Hz");
    w.Source(est.Of({"sensors", "imu", "gyro", "noise_density"}, imu_note));
    w.Float(2, ".gyro_noise_density_radps_per_sqrthz = ", "estimator.gyro_noise_density_radps_per_sqrthz",
            imu.gyro.noise_density, "rad/s/sqrt(Hz)");
    w.Source(est.Of({"sensors", "imu", "gyro", "bias_random_walk"}, rw_note));
    w.Float(2, ".gyro_bias_random_walk_radps2_per_sqrthz = ", "estimator.gyro_bias_random_walk_radps2_per_sqrthz",
            imu.gyro.bias_random_walk, "rad/s^2/sqrt(Hz)");
    w.Source(est.Of({"sensors", "imu", "accel", "noise_density"}, imu_note));
    w.Float(2, ".accel_noise_density_mps2_per_sqrthz = ", "estimator.accel_noise_density_mps2_per_sqrthz",
            imu.accel.noise_density, "m/s^2/sqrt(Hz)");
    w.Source(est.Of({"sensors", "imu", "accel", "bias_random_walk"}, rw_note));
    w.Float(2, ".accel_bias_random_walk_mps3_per_sqrthz = ", "estimator.accel_bias_random_walk_mps3_per_sqrthz",
            imu.accel.bias_random_walk, "m/s^3/sqrt(Hz)");
    w.Source(est.Of({"sensors", "uwb", "rate_hz"}, "Section 5.2's 100 Hz (" + spec_note + ")"));
    w.Float(2, ".uwb_rate_hz = ", "estimator.uwb_rate_hz", e.uwb.rate_hz, "Hz");
    // A calibrated site's range residual sigma is a measurement of this installation's UWB noise:
    // like the calibrated lever arm below, it beats an assumed value. It feeds the three places
    // the paper uses its 0.018 m^2: the range update, eq. (38)'s r and the multilateration sigma.
    const bool has_cal_sigma = cal && cal->range_model && cal->range_model->residual_sigma_m.has_value();
    const double cal_sigma = has_cal_sigma ? cal->range_model->residual_sigma_m.value() : 0.0;
    const std::string cal_note =
        has_cal_sigma ? fs::path(opt.calibration).filename().string() + " range_model.residual_sigma_m (calibrated)"
                      : std::string();
    const double range_var = has_cal_sigma ? cal_sigma * cal_sigma : e.uwb.noise_variance;
    w.Source(has_cal_sigma ? cal_note + ", squared"
                           : est.Of({"sensors", "uwb", "noise_variance_m2"}, "the paper's 0.018 m^2 (eq. 38)"));
    w.Float(2, ".uwb_range_noise_variance_m2 = ", "estimator.uwb_range_noise_variance_m2", range_var, "m^2");
    w.Source(est.Of({"range_kf", "process_variance_m2"}, "the paper's q = 1e-4 m^2 (eq. 38)"));
    w.Float(2, ".range_kf_q_m2 = ", "estimator.range_kf_q_m2", e.range_kf.process_variance, "m^2");
    w.Source(has_cal_sigma ? cal_note + ", squared"
                           : est.Of({"range_kf", "measurement_variance_m2"}, "the paper's r = 0.018 m^2 (eq. 38)"));
    w.Float(2, ".range_kf_r_m2 = ", "estimator.range_kf_r_m2",
            has_cal_sigma ? range_var : e.range_kf.measurement_variance, "m^2");
    w.Source(has_cal_sigma ? cal_note : est.Of({"multilateration_range_sigma_m"}, "sqrt(0.018) m (" + spec_note + ")"));
    w.Float(2, ".multilateration_range_sigma_m = ", "estimator.multilateration_range_sigma_m",
            has_cal_sigma ? cal_sigma : e.multilateration_range_sigma_m, "m");
    w.Source(est.Of({"gate_probability"}, spec_note));
    w.Int(2, ".ekf_gate_enabled = ", "estimator.ekf_gate_enabled", gated ? 1 : 0, "0/1");
    w.Source(est.Of({"estimator"}, spec_note));
    w.Int(2, ".ekf_gate_dof = ", "estimator.ekf_gate_dof", gate_dof, "-");
    w.Source(est.Of({"gate_probability"}, spec_note));
    w.Float(2, ".ekf_gate_probability = ", "estimator.ekf_gate_probability", e.gate_probability, "-");
    w.Source("chi-square quantile of ekf_gate_probability at ekf_gate_dof (ChiSquareGate)");
    w.Float(2, ".ekf_gate_chi2 = ", "estimator.ekf_gate_chi2",
            gated ? ChiSquareGate(gate_dof, e.gate_probability) : 0.0, "-, 0 when the gate is off");
    w.Source(est.Of({"complementary", "k_p"}, spec_note));
    w.Float(2, ".cf_k_p_radps = ", "estimator.cf_k_p_radps", e.complementary.k_p, "rad/s");
    w.Source(est.Of({"complementary", "k_i"}, spec_note));
    w.Float(2, ".cf_k_i_radps2 = ", "estimator.cf_k_i_radps2", e.complementary.k_i, "rad/s^2");
    w.Source(est.Of({"complementary", "k_acc"}, spec_note));
    w.Float(2, ".cf_k_acc = ", "estimator.cf_k_acc", e.complementary.k_acc, "-");
    w.Source(e.magnetometer.enabled ? est.Of({"complementary", "k_mag"}, spec_note)
                                    : est.Of({"sensors", "magnetometer", "enabled"}, spec_note) + ": magnetometer off");
    w.Float(2, ".cf_k_mag = ", "estimator.cf_k_mag", e.magnetometer.enabled ? e.complementary.k_mag : 0.0, "-");
    w.Source(est.Of({"complementary", "accel_gate"}, spec_note));
    w.Float(2, ".cf_accel_gate = ", "estimator.cf_accel_gate", e.complementary.accel_gate, "-, share of g");
    w.Source(est.Of({"complementary", "max_bias_radps"}, spec_note));
    w.Float(2, ".cf_max_bias_radps = ", "estimator.cf_max_bias_radps", e.complementary.max_bias_radps, "rad/s");
    if (cal && cal->range_model && cal->range_model->tag_offset_B_m) {
      // The calibrated lever arm is a measurement of this airframe; it beats any assumed one.
      w.Source(fs::path(opt.calibration).filename().string() + " range_model.tag_offset_B (calibrated)");
      w.Floats(2, ".tag_offset_B_m = ", "estimator.tag_offset_B_m", F3(*cal->range_model->tag_offset_B_m), "m");
    } else {
      w.Source(est.Of({"sensors", "uwb", "tag_offset_m"}, spec_note));
      w.Floats(2, ".tag_offset_B_m = ", "estimator.tag_offset_B_m", F3(e.uwb.tag_offset_B), "m");
    }
    w.Line("};");
  }
  // A trailing comma after a scalar initialiser in braces is valid C; for the
  // `[3] =` forms the Writer emits "{..},": fix those lines into declarations.
  std::string body = w.text();
  {
    std::string fixed;
    std::istringstream in(body);
    std::string line, prev;
    bool pending = false;
    while (std::getline(in, line)) {
      if (pending) {
        const auto pos = line.find("},  /*");
        if (pos != std::string::npos) line.replace(pos, 6, "};  /*");
        pending = false;
      }
      if (line.size() > 2 && line.compare(line.size() - 2, 2, " =") == 0) pending = true;
      fixed += line + "\n";
    }
    body = fixed;
  }
  for (const Entry& e : w.entries()) {
    for (float f : e.f) {
      if (!std::isfinite(f)) {
        const std::string file = e.path.rfind("controller.", 0) == 0  ? opt.gains
                                 : e.path.rfind("estimator.", 0) == 0 ? (est.path.empty() ? opt.gains : est.path)
                                                                      : opt.calibration;
        throw io::InputError(file, 0, e.path, "value is not finite in float32");
      }
    }
  }
  res.values_crc32 = ValuesCrc(w.entries());

  // --- header ---------------------------------------------------------------------
  const std::string gains_sha = Sha256Hex(GainsBytes(opt.gains));
  const std::string cal_sha = cal ? Sha256Hex(ReadWhole(opt.calibration)) : "";
  const std::string vehicle_note =
      opt.vehicle.empty() ? res.report.vehicle_source : fs::path(opt.vehicle).filename().string();
  std::ostringstream h;
  h << "/*\n * quadsmc_config.h: written by `quadsmc export`; do not edit (re-export instead).\n"
    << " * schema:        " << kConfigSchema << " (QUADSMC_CONFIG_SCHEMA_VERSION " << kConfigSchemaVersion << ")\n"
    << " * tool:          quadsmc " << QUADSMC_VERSION << "\n"
    << " * gains:         " << fs::path(opt.gains).filename().string() << " sha256 " << gains_sha << "\n"
    << " * controller:    " << io::ControllerName(gains) << " (controller_kind " << p.controller_kind << ")\n"
    << " * calibration:   "
    << (cal ? fs::path(opt.calibration).filename().string() + " sha256 " + cal_sha : std::string("none")) << "\n"
    << " * vehicle:       " << vehicle_note << "\n"
    << " * estimation:    " << est.summary << "\n"
    << " * values crc32:  " << Hex32(res.values_crc32) << " (CRC-32/ISO-HDLC over the little-endian IEEE-754 binary32\n"
    << " *                bytes of every value below in order, integers as int32; see docs/export.md)\n"
    << " * verification:  " << (passed ? "" : "FORCED, FAILED: ") << res.report.Summary() << "\n"
    << " * Units are SI; each value's unit is in its comment. All floats are float32.\n */\n"
    << "#ifndef QUADSMC_CONFIG_H_\n#define QUADSMC_CONFIG_H_\n\n#include \"quadsmc_control.h\"\n\n"
    << "#define QUADSMC_CONFIG_SCHEMA_VERSION " << kConfigSchemaVersion << "\n"
    << "#define QUADSMC_CONFIG_CONTROLLER_KIND " << p.controller_kind
    << "  /* QUADSMC_CONTROLLER_SMC 0, _PD 1, _PID 2 */\n"
    << "#define QUADSMC_CONFIG_VALUES_CRC32 " << Hex32(res.values_crc32) << "\n"
    << "#define QUADSMC_CONFIG_VERIFIED " << (passed ? 1 : 0) << "  /* 0: exported with --force */\n\n"
    << "/* Compile-time schema checks (C99 has no _Static_assert: a negative array size fails). */\n"
    << "typedef char quadsmc_config_schema_matches_control_h[(QUADSMC_CONTROL_SCHEMA_VERSION == "
       "QUADSMC_CONFIG_SCHEMA_VERSION) ? 1 : -1];\n"
    << "#if defined(QUADSMC_EXPECTED_CONFIG_SCHEMA_VERSION) && \\\n"
    << "    (QUADSMC_EXPECTED_CONFIG_SCHEMA_VERSION != QUADSMC_CONFIG_SCHEMA_VERSION)\n"
    << "#error \"quadsmc_config.h: schema version differs from the one this firmware was written for\"\n#endif\n\n"
    << body << "\n#endif /* QUADSMC_CONFIG_H_ */\n";

  // --- manifest -------------------------------------------------------------------
  nlohmann::json man;
  man["schema"] = kConfigSchema;
  man["schema_version"] = kConfigSchemaVersion;
  man["tool"] = std::string("quadsmc ") + QUADSMC_VERSION;
  man["controller"] = io::ControllerName(gains);
  man["inputs"]["gains"] = {{"file", fs::path(opt.gains).filename().string()}, {"sha256", gains_sha}};
  if (cal)
    man["inputs"]["calibration"] = {{"file", fs::path(opt.calibration).filename().string()}, {"sha256", cal_sha}};
  man["inputs"]["vehicle"] = vehicle_note;
  man["inputs"]["estimation"] = est.summary;
  char crc[16];
  std::snprintf(crc, sizeof crc, "0x%08X", res.values_crc32);
  man["values_crc32"] = crc;
  man["values"] = EntriesJson(w.entries());
  man["absent"] = absent;
  nlohmann::json ver;
  ver["passed"] = passed;
  ver["forced"] = !passed;
  ver["summary"] = res.report.Summary();
  ver["tuner_verdict"] = res.report.tuner_verdict;
  for (const auto& s : res.report.scenarios) {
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
  man["verification"] = ver;

  res.files["quadsmc_config.h"] = h.str();
  res.files["quadsmc_control.h"] = ControlHeaderSource();
  res.files["quadsmc_control.c"] = ControlCSource();
  res.files["quadsmc_manifest.json"] = man.dump(2) + "\n";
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
