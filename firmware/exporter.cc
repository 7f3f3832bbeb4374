#include "firmware/exporter.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/calibration_file.h"
#include "firmware/checksums.h"
#include "firmware/sil_controller.h"
#include "io/embedded_data.h"
#include "io/gains_io.h"
#include "io/input_error.h"
#include "io/scenario_io.h"
#include "io/yaml_reader.h"

#ifndef QUADSMC_VERSION
#define QUADSMC_VERSION "unknown"
#endif

namespace quadsmc::firmware {

const std::string& ControlHeaderSource() {
  static const std::string s =
#include "firmware/quadsmc_control_h.inc"
      ;
  return s;
}
const std::string& ControlCSource() {
  static const std::string s =
#include "firmware/quadsmc_control_c.inc"
      ;
  return s;
}

namespace {

namespace fs = std::filesystem;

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
       << " [" << unit << "] */\n";
    entries_.push_back(Entry{path, std::move(v), {}, unit});
  }
  void Float(int indent, const std::string& c_field, const std::string& path, double v, const std::string& unit) {
    Floats(indent, c_field, path, {static_cast<float>(v)}, unit);
  }
  void Int(int indent, const std::string& c_field, const std::string& path, int v, const std::string& unit) {
    h_ << std::string(indent, ' ') << c_field << v << ",  /* " << path << " [" << unit << "] */\n";
    entries_.push_back(Entry{path, {}, {v}, unit});
  }
  std::string text() const { return h_.str(); }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::ostringstream h_;
  std::vector<Entry> entries_;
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

int KeyLine(const std::string& path_or_name, const std::string& key) {
  try {
    const YAML::Node root = fs::is_regular_file(path_or_name)
                                ? io::LoadYamlFile(path_or_name)
                                : io::LoadYamlString(GainsBytes(path_or_name), path_or_name);
    if (root.IsMap() && root[key]) return root[key].Mark().line + 1;
  } catch (const std::exception&) {
  }
  return 0;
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
    arr.push_back({{"name", e.path}, {"value", v}, {"unit", e.unit}});
  }
  return arr;
}

}  // namespace

ExportResult BuildExport(const ExportOptions& opt) {
  // --- inputs -----------------------------------------------------------------
  const io::GainsFile gf = io::ReadGainsFile(opt.gains);
  const auto* smc = std::get_if<SmcGains>(&gf.gains);
  if (smc == nullptr) {
    throw io::InputError(opt.gains, KeyLine(opt.gains, "controller"), "controller",
                         "PD gains cannot be exported: the firmware controller (quadsmc_control.c) is SMC+SMC");
  }
  std::optional<VehicleParams> vehicle_override;
  if (!opt.vehicle.empty()) vehicle_override = io::ReadVehicle(opt.vehicle);
  std::optional<CalibrationFile> cal;
  if (!opt.calibration.empty()) cal = ReadCalibrationFile(opt.calibration);

  // --- verification -------------------------------------------------------------
  ExportResult res;
  res.report = VerifyGains(*smc, gf.validation, opt.gains, vehicle_override);
  const bool passed = res.report.passed();
  if (!passed && !opt.force) {
    throw ExportRefused("export refused (" + opt.gains + "): " + res.report.Summary() +
                        "; nothing written (use --force to export anyway)");
  }

  // The exported timing and vehicle are those every validation scenario flew.
  const std::vector<Scenario> scs = ValidationScenarios(*smc, gf.validation, opt.gains, vehicle_override, nullptr);
  const Scenario& ref = scs.front();
  const quadsmc_controller_params p = MakeControllerParams(*smc, ref.vehicle, ref.rates, CascadeSettingsOf(ref));
  for (std::size_t i = 1; i < scs.size(); ++i) {
    const quadsmc_controller_params q = MakeControllerParams(*smc, scs[i].vehicle, scs[i].rates, CascadeSettingsOf(scs[i]));
    if (std::memcmp(&p.vehicle, &q.vehicle, sizeof p.vehicle) != 0 || std::memcmp(&p.timing, &q.timing, sizeof p.timing) != 0) {
      throw io::InputError(opt.gains, 0, "validation.scenarios",
                           "scenarios '" + res.report.scenario_sources.front() + "' and '" +
                               res.report.scenario_sources[i] +
                               "' differ in vehicle or loop rates; one export serves one vehicle (use --vehicle)");
    }
  }
  const VehicleParams& veh = ref.vehicle;
  const CascadeSettings cs = CascadeSettingsOf(ref);

  // --- values -------------------------------------------------------------------
  Writer w;
  w.Line("static const quadsmc_controller_params quadsmc_config_controller = {");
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
  w.Line("  .vehicle = {");
  w.Float(4, ".mass_kg = ", "controller.vehicle.mass_kg", veh.mass_kg, "kg");
  w.Floats(4, ".inertia_B_kgm2 = ", "controller.vehicle.inertia_B_kgm2", F33(veh.inertia_B_kgm2), "kg m^2, row-major", 3);
  w.Floats(4, ".drag_Ns_per_m = ", "controller.vehicle.drag_Ns_per_m", F3(veh.drag_Ns_per_m), "N s/m");
  w.Float(4, ".gravity_mps2 = ", "controller.vehicle.gravity_mps2", veh.gravity_mps2, "m/s^2");
  w.Float(4, ".arm_length_m = ", "controller.vehicle.arm_length_m", veh.arm_length_m, "m");
  w.Float(4, ".yaw_moment_per_thrust_m = ", "controller.vehicle.yaw_moment_per_thrust_m", veh.yaw_moment_per_thrust_m, "m");
  w.Int(4, ".motor_limits_enabled = ", "controller.vehicle.motor_limits_enabled", p.vehicle.motor_limits_enabled, "0/1");
  w.Float(4, ".motor_thrust_min_N = ", "controller.vehicle.motor_thrust_min_N", p.vehicle.motor_thrust_min_N, "N, 0 when limits are off");
  w.Float(4, ".motor_thrust_max_N = ", "controller.vehicle.motor_thrust_max_N", p.vehicle.motor_thrust_max_N, "N, 0 when limits are off");
  w.Line("  },");
  w.Line("  .timing = {");
  w.Float(4, ".outer_rate_hz = ", "controller.timing.outer_rate_hz", ref.rates.outer_hz, "Hz");
  w.Float(4, ".inner_rate_hz = ", "controller.timing.inner_rate_hz", ref.rates.inner_hz, "Hz");
  w.Float(4, ".rate_filter_time_constant_s = ", "controller.timing.rate_filter_time_constant_s",
          cs.rate_filter_time_constant_s, "s");
  w.Int(4, ".rate_source = ", "controller.timing.rate_source", p.timing.rate_source,
        "0 numerical, 1 feedforward");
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
        if (a.position_sigma_m) w.Floats(4, ".position_sigma_m = ", pre + "position_sigma_m", F3(*a.position_sigma_m), "m");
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
        throw io::InputError(e.path.rfind("controller.", 0) == 0 ? opt.gains : opt.calibration, 0, e.path,
                             "value is not finite in float32");
      }
    }
  }
  res.values_crc32 = ValuesCrc(w.entries());

  // --- header ---------------------------------------------------------------------
  const std::string gains_sha = Sha256Hex(GainsBytes(opt.gains));
  const std::string cal_sha = cal ? Sha256Hex(ReadWhole(opt.calibration)) : "";
  const std::string vehicle_note = opt.vehicle.empty() ? "the validation scenarios' vehicle (" + veh.name + ")"
                                                       : fs::path(opt.vehicle).filename().string();
  std::ostringstream h;
  h << "/*\n * quadsmc_config.h: written by `quadsmc export`; do not edit (re-export instead).\n"
    << " * schema:        " << kConfigSchema << " (QUADSMC_CONFIG_SCHEMA_VERSION " << kConfigSchemaVersion << ")\n"
    << " * tool:          quadsmc " << QUADSMC_VERSION << "\n"
    << " * gains:         " << fs::path(opt.gains).filename().string() << " sha256 " << gains_sha << "\n"
    << " * calibration:   "
    << (cal ? fs::path(opt.calibration).filename().string() + " sha256 " + cal_sha : std::string("none")) << "\n"
    << " * vehicle:       " << vehicle_note << "\n"
    << " * values crc32:  " << Hex32(res.values_crc32)
    << " (CRC-32/ISO-HDLC over the little-endian IEEE-754 binary32\n"
    << " *                bytes of every value below in order, integers as int32; see docs/export.md)\n"
    << " * verification:  " << (passed ? "" : "FORCED, FAILED: ") << res.report.Summary() << "\n"
    << " * Units are SI; each value's unit is in its comment. All floats are float32.\n */\n"
    << "#ifndef QUADSMC_CONFIG_H_\n#define QUADSMC_CONFIG_H_\n\n#include \"quadsmc_control.h\"\n\n"
    << "#define QUADSMC_CONFIG_SCHEMA_VERSION " << kConfigSchemaVersion << "\n"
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
  man["inputs"]["gains"] = {{"file", fs::path(opt.gains).filename().string()}, {"sha256", gains_sha}};
  if (cal) man["inputs"]["calibration"] = {{"file", fs::path(opt.calibration).filename().string()}, {"sha256", cal_sha}};
  man["inputs"]["vehicle"] = vehicle_note;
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
  const fs::path target = fs::absolute(fs::path(out_dir)).lexically_normal();
  const fs::path parent = target.parent_path();
  const std::string tag = "." + target.filename().string() + ".tmp." + std::to_string(::getpid());
  const fs::path tmp = parent / tag;
  const fs::path old = parent / ("." + target.filename().string() + ".old." + std::to_string(::getpid()));
  std::error_code ec;
  if (fs::exists(target) && !fs::is_directory(target)) {
    throw std::runtime_error(out_dir + ": exists and is not a folder");
  }
  try {
    fs::create_directories(parent);
    fs::remove_all(tmp, ec);
    fs::create_directory(tmp);
    for (const auto& [name, text] : files) {
      std::ofstream o(tmp / name, std::ios::binary);
      o << text;
      o.flush();
      if (!o) throw std::runtime_error((tmp / name).string() + ": write failed");
    }
    if (fs::exists(target)) fs::rename(target, old);
    fs::rename(tmp, target);
  } catch (const std::exception& e) {
    fs::remove_all(tmp, ec);
    if (fs::exists(old) && !fs::exists(target)) fs::rename(old, target, ec);
    throw std::runtime_error(out_dir + ": cannot write the export (" + e.what() + ")");
  }
  fs::remove_all(old, ec);
}

ExportResult RunExport(const ExportOptions& options) {
  ExportResult r = BuildExport(options);
  WriteFolderAtomically(options.out_dir, r.files);
  return r;
}

}  // namespace quadsmc::firmware
