#include "quadsmc/io/gains_io.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::io {

namespace {

// outer.max_tilt_deg / outer.max_thrust_N: the outer law's thrust-vector bound (absent: not bounded).
ThrustVectorBound ReadThrustBound(YamlMap& outer) {
  const double kInf = std::numeric_limits<double>::infinity();
  ThrustVectorBound b;
  if (outer.Has("max_tilt_deg")) {
    const double deg = outer.GetDouble("max_tilt_deg");
    if (!(deg > 0.0 && deg < 90.0)) outer.Fail("max_tilt_deg", "must be in (0, 90)");
    b.max_tilt_rad = deg * M_PI / 180.0;
  }
  b.max_thrust_N = outer.Has("max_thrust_N") ? outer.GetPositive("max_thrust_N") : kInf;
  return b;
}

}  // namespace

GainsFile ParseGains(const YAML::Node& node, const std::string& file, const std::string& path) {
  YamlMap root(node, file, path);
  GainsFile out;
  const std::string schema = root.GetString("schema", kGainsSchema);
  if (schema != kGainsSchema) root.Fail("schema", "unsupported schema '" + schema + "' (this version reads " + kGainsSchema + ")");
  const std::string controller = root.GetChoice("controller", {"smc", "pd", "pid"}, "smc");
  YamlMap outer = root.GetMap("outer");
  YamlMap inner = root.GetMap("inner");
  if (controller == "smc") {
    SmcGains g;
    g.outer.c = outer.GetPositiveVec3OrScalar("c", g.outer.c);
    g.outer.k = outer.GetPositiveVec3OrScalar("k", g.outer.k);
    g.outer.eta = outer.GetPositiveVec3OrScalar("eta", g.outer.eta);
    g.outer.phi = outer.GetPositiveVec3OrScalar("phi", g.outer.phi);
    g.inner.beta = inner.GetPositiveVec3OrScalar("beta", g.inner.beta);
    g.inner.lambda = inner.GetPositiveVec3OrScalar("lambda", g.inner.lambda);
    g.inner.gamma = inner.GetPositiveVec3OrScalar("gamma", g.inner.gamma);
    g.inner.phi = inner.GetPositiveVec3OrScalar("phi", g.inner.phi);
    g.inner.epsilon = inner.GetPositive("epsilon", g.inner.epsilon);
    g.outer.thrust_bound = ReadThrustBound(outer);
    out.gains = g;
  } else if (controller == "pid") {
    PidGains g;
    g.kp = outer.GetPositiveVec3OrScalar("kp", g.kp);
    g.kd = outer.GetPositiveVec3OrScalar("kd", g.kd);
    g.ki = outer.GetNonNegativeVec3OrScalar("ki", g.ki);
    g.integral_limit_mps2 = outer.GetPositiveVec3OrScalar("integral_limit_mps2", g.integral_limit_mps2);
    g.kR = inner.GetPositiveVec3OrScalar("kR", g.kR);
    g.kw = inner.GetPositiveVec3OrScalar("kw", g.kw);
    g.kI_R = inner.GetNonNegativeVec3OrScalar("kI", g.kI_R);
    g.integral_limit_R_radps2 = inner.GetPositiveVec3OrScalar("integral_limit_radps2", g.integral_limit_R_radps2);
    g.thrust_bound = ReadThrustBound(outer);
    out.gains = g;
  } else {
    PdGains g;
    g.kp = outer.GetPositiveVec3OrScalar("kp", g.kp);
    g.kd = outer.GetPositiveVec3OrScalar("kd", g.kd);
    g.kR = inner.GetPositiveVec3OrScalar("kR", g.kR);
    g.kw = inner.GetPositiveVec3OrScalar("kw", g.kw);
    g.thrust_bound = ReadThrustBound(outer);
    out.gains = g;
  }
  outer.Finish();
  inner.Finish();
  for (const char* key : {"provenance", "validation", "cost"}) {
    if (root.Has(key)) {
      const YAML::Node n = root.node()[key];
      if (!n.IsMap()) root.Fail(key, "expected a mapping");
      (std::string(key) == "provenance" ? out.provenance : std::string(key) == "validation" ? out.validation : out.cost) = n;
    }
    root.Ignore(key);
  }
  root.Finish();
  return out;
}

GainsFile ReadGainsFile(const std::string& path_or_name) {
  if (IsRegularFile(path_or_name)) return ParseGains(LoadYamlFile(path_or_name), path_or_name, "");
  if (auto text = EmbeddedFile("gains", path_or_name)) {
    const std::string name = "<built-in gains " + path_or_name + ">";
    return ParseGains(LoadYamlString(*text, name), name, "");
  }
  throw InputError(path_or_name, 0, "",
                   NotAFileReason(path_or_name) + ", and not a built-in gains name (paper_smc, paper_pd, paper_pid)");
}

std::string ControllerName(const ControllerGains& g) {
  if (std::holds_alternative<SmcGains>(g)) return "smc";
  return std::holds_alternative<PidGains>(g) ? "pid" : "pd";
}

namespace {
void EmitVec(YAML::Emitter& out, const char* key, const Vec3d& v) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) out << v[i];
  out << YAML::EndSeq;
}
// The bound's entries that are set (an unbounded law writes none: the paper's files are unchanged).
void EmitThrustBound(YAML::Emitter& out, const ThrustVectorBound& b) {
  if (std::isfinite(b.max_tilt_rad)) out << YAML::Key << "max_tilt_deg" << YAML::Value << b.max_tilt_rad * 180.0 / M_PI;
  if (std::isfinite(b.max_thrust_N)) out << YAML::Key << "max_thrust_N" << YAML::Value << b.max_thrust_N;
}
}  // namespace

void EmitGains(YAML::Emitter& out, const ControllerGains& gains) {
  out << YAML::Key << "schema" << YAML::Value << kGainsSchema;
  out << YAML::Key << "controller" << YAML::Value << ControllerName(gains);
  if (const auto* g = std::get_if<SmcGains>(&gains)) {
    out << YAML::Key << "outer" << YAML::Value << YAML::BeginMap;
    EmitVec(out, "c", g->outer.c);
    EmitVec(out, "k", g->outer.k);
    EmitVec(out, "eta", g->outer.eta);
    EmitVec(out, "phi", g->outer.phi);
    EmitThrustBound(out, g->outer.thrust_bound);
    out << YAML::EndMap << YAML::Key << "inner" << YAML::Value << YAML::BeginMap;
    EmitVec(out, "beta", g->inner.beta);
    EmitVec(out, "lambda", g->inner.lambda);
    EmitVec(out, "gamma", g->inner.gamma);
    EmitVec(out, "phi", g->inner.phi);
    out << YAML::Key << "epsilon" << YAML::Value << g->inner.epsilon;
    out << YAML::EndMap;
  } else if (const auto* pid = std::get_if<PidGains>(&gains)) {
    out << YAML::Key << "outer" << YAML::Value << YAML::BeginMap;
    EmitVec(out, "kp", pid->kp);
    EmitVec(out, "kd", pid->kd);
    EmitVec(out, "ki", pid->ki);
    EmitVec(out, "integral_limit_mps2", pid->integral_limit_mps2);
    EmitThrustBound(out, pid->thrust_bound);
    out << YAML::EndMap << YAML::Key << "inner" << YAML::Value << YAML::BeginMap;
    EmitVec(out, "kR", pid->kR);
    EmitVec(out, "kw", pid->kw);
    EmitVec(out, "kI", pid->kI_R);
    EmitVec(out, "integral_limit_radps2", pid->integral_limit_R_radps2);
    out << YAML::EndMap;
  } else {
    const auto& p = std::get<PdGains>(gains);
    out << YAML::Key << "outer" << YAML::Value << YAML::BeginMap;
    EmitVec(out, "kp", p.kp);
    EmitVec(out, "kd", p.kd);
    EmitThrustBound(out, p.thrust_bound);
    out << YAML::EndMap << YAML::Key << "inner" << YAML::Value << YAML::BeginMap;
    EmitVec(out, "kR", p.kR);
    EmitVec(out, "kw", p.kw);
    out << YAML::EndMap;
  }
}

std::string GainsToYaml(const ControllerGains& g) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  EmitGains(out, g);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace quadsmc::io
