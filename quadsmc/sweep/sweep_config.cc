#include "quadsmc/sweep/sweep_config.h"

#include <algorithm>
#include <filesystem>

#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::sweep {

namespace fs = std::filesystem;

namespace {

// Draw slots of the counter-based generator, one pair per quantity (a normal
// draw uses both), fixed so that adding a quantity to a file leaves the draws
// of the others unchanged.
int SlotOf(Quantity q) { return 2 * static_cast<int>(q); }

/// {uniform: [lo, hi]} or {normal: [mean, sigma]}, plus `unit` when allowed.
Deviation ParseDeviation(io::YamlMap m, bool unit_allowed, bool default_percent) {
  Deviation d;
  d.percent = default_percent;
  const bool uni = m.Has("uniform"), nor = m.Has("normal");
  if (uni == nor)
    m.Fail(uni ? "normal" : "uniform", "give exactly one of 'uniform: [min, max]' or 'normal: [mean, sigma]'");
  const std::string key = uni ? "uniform" : "normal";
  const std::vector<double> v = m.GetDoubleList(key);
  if (v.size() != 2) m.Fail(key, "expected a list of two numbers");
  if (uni) {
    d.dist.kind = Distribution::Kind::kUniform;
    d.dist.min = v[0];
    d.dist.max = v[1];
    if (!(v[0] <= v[1])) m.Fail(key, "min must not exceed max");
  } else {
    d.dist.kind = Distribution::Kind::kNormal;
    d.dist.mean = v[0];
    d.dist.sigma = v[1];
    if (!(v[1] >= 0.0)) m.Fail(key, "sigma must be >= 0");
  }
  if (unit_allowed) {
    d.percent = m.GetChoice("unit", {"pct", "abs"}, default_percent ? "pct" : "abs") == "pct";
  }
  m.Finish();
  return d;
}

struct Reader {
  SweepConfig* c;
  void Add(Quantity q, const Deviation& d, const std::string& column) {
    c->inputs.push_back({q, d, column, SlotOf(q)});
  }
};

/// Checks that the extreme draws keep every base vehicle physical.
void CheckBounds(const SweepConfig& c, io::YamlMap& vary) {
  double mass_lo = 0.0, payload_lo = 0.0;
  bool mass_pct = true, payload_pct = true;
  for (const VariedInput& in : c.inputs) {
    const double lo = in.deviation.dist.Lowest();
    if (in.quantity == Quantity::kMass) mass_lo = lo, mass_pct = in.deviation.percent;
    if (in.quantity == Quantity::kPayloadMass) payload_lo = lo, payload_pct = in.deviation.percent;
  }
  for (const Scenario& s : c.scenarios) {
    const double m0 = s.vehicle.mass_kg;
    const double m_lo =
        m0 + (mass_pct ? mass_lo / 100.0 * m0 : mass_lo) + (payload_pct ? payload_lo / 100.0 * m0 : payload_lo);
    if (!(m_lo > 0.0)) vary.Fail("mass", "the lowest draw leaves scenario '" + s.name + "' without positive mass");
    for (const VariedInput& in : c.inputs) {
      const double lo = in.deviation.dist.Lowest();
      switch (in.quantity) {
        case Quantity::kInertia:
          if (!(lo > -100.0)) vary.Fail("inertia", "the lowest draw must stay above -100 %");
          break;
        case Quantity::kDrag: {
          const double d0 = s.vehicle.drag_Ns_per_m.minCoeff();
          if (!((in.deviation.percent ? d0 * (1.0 + lo / 100.0) : d0 + lo) >= 0.0)) {
            vary.Fail("drag", "the lowest draw gives scenario '" + s.name + "' a negative drag");
          }
          break;
        }
        case Quantity::kMotorMax:
          if (s.vehicle.motor_limits_enabled) {
            const double t0 = s.vehicle.motor_thrust_max_N;
            if (!((in.deviation.percent ? t0 * (1.0 + lo / 100.0) : t0 + lo) > s.vehicle.motor_thrust_min_N)) {
              vary.Fail("motor_max", "the lowest draw puts scenario '" + s.name + "' below its motor minimum");
            }
          }
          break;
        case Quantity::kMotorTimeConstant: {
          const double tau0 = s.vehicle.motor_dynamics.time_constant_s;
          if (!((in.deviation.percent ? tau0 * (1.0 + lo / 100.0) : tau0 + lo) >= 0.0)) {
            vary.Fail("motor_time_constant",
                      "the lowest draw gives scenario '" + s.name + "' a negative time constant");
          }
          if (!(in.deviation.dist.Highest() <= (in.deviation.percent ? 1000.0 : 10.0))) {
            vary.Fail("motor_time_constant", "the highest draw is beyond 10 s (or +1000 %)");
          }
          break;
        }
        case Quantity::kComputationDelay:
          if (!(lo >= 0.0) || !(in.deviation.dist.Highest() <= 100.0)) {
            vary.Fail("computation_delay_periods", "draws must lie in [0, 100] periods");
          }
          break;
        case Quantity::kPayloadTime:
          if (!(lo >= 0.0)) vary.Fail("payload", "t_s draws must be >= 0");
          break;
        case Quantity::kGustSigma:
          if (!(lo >= 0.0)) vary.Fail("gust_W", "sigma_N draws must be >= 0");
          break;
        default:
          break;
      }
    }
  }
}

void ParseVary(io::YamlMap vary, SweepConfig* c) {
  Reader r{c};
  if (vary.Has("com_offset") || vary.Has("centre_of_mass") || vary.Has("center_of_mass")) {
    vary.Fail(
        vary.Has("com_offset") ? "com_offset" : (vary.Has("centre_of_mass") ? "centre_of_mass" : "center_of_mass"),
        "the plant model has no centre-of-mass offset (the body frame is at the centre of mass), so it "
        "cannot be varied");
  }
  if (auto m = vary.GetOptionalMap("mass")) {
    const Deviation d = ParseDeviation(*m, true, true);
    r.Add(Quantity::kMass, d, d.percent ? "mass_pct" : "mass_kg");
  }
  if (auto m = vary.GetOptionalMap("inertia"))
    r.Add(Quantity::kInertia, ParseDeviation(*m, false, true), "inertia_pct");
  if (auto m = vary.GetOptionalMap("drag")) {
    const Deviation d = ParseDeviation(*m, true, true);
    r.Add(Quantity::kDrag, d, d.percent ? "drag_pct" : "drag_Ns_per_m");
  }
  if (auto m = vary.GetOptionalMap("motor_max")) {
    const Deviation d = ParseDeviation(*m, true, true);
    r.Add(Quantity::kMotorMax, d, d.percent ? "motor_max_pct" : "motor_max_N");
  }
  if (auto p = vary.GetOptionalMap("payload")) {
    r.Add(Quantity::kPayloadTime, ParseDeviation(p->GetMap("t_s"), false, false), "payload_t_s");
    const Deviation d = ParseDeviation(p->GetMap("mass"), true, true);
    r.Add(Quantity::kPayloadMass, d, d.percent ? "payload_pct" : "payload_kg");
    p->Finish();
  }
  const char* axes[3] = {"x", "y", "z"};
  if (auto f = vary.GetOptionalMap("force_W")) {
    for (int a = 0; a < 3; ++a) {
      if (auto m = f->GetOptionalMap(axes[a])) {
        r.Add(static_cast<Quantity>(static_cast<int>(Quantity::kForceX) + a), ParseDeviation(*m, false, false),
              std::string("force_") + axes[a] + "_N");
      }
    }
    f->Finish();
  }
  if (auto f = vary.GetOptionalMap("torque_B")) {
    for (int a = 0; a < 3; ++a) {
      if (auto m = f->GetOptionalMap(axes[a])) {
        r.Add(static_cast<Quantity>(static_cast<int>(Quantity::kTorqueX) + a), ParseDeviation(*m, false, false),
              std::string("torque_") + axes[a] + "_Nm");
      }
    }
    f->Finish();
  }
  if (auto g = vary.GetOptionalMap("gust_W")) {
    r.Add(Quantity::kGustSigma, ParseDeviation(g->GetMap("sigma_N"), false, false), "gust_sigma_N");
    c->gust_correlation_time_s = g->GetPositive("correlation_time_s", 0.5);
    c->random_gust_seed = g->GetBool("random_seed", true);
    g->Finish();
  }
  if (auto f = vary.GetOptionalMap("initial_position_m")) {
    for (int a = 0; a < 3; ++a) {
      if (auto m = f->GetOptionalMap(axes[a])) {
        r.Add(static_cast<Quantity>(static_cast<int>(Quantity::kInitX) + a), ParseDeviation(*m, false, false),
              std::string("init_") + axes[a] + "_m");
      }
    }
    f->Finish();
  }
  if (auto m = vary.GetOptionalMap("motor_time_constant")) {
    const Deviation d = ParseDeviation(*m, true, true);
    r.Add(Quantity::kMotorTimeConstant, d, d.percent ? "motor_time_constant_pct" : "motor_time_constant_s");
  }
  if (auto m = vary.GetOptionalMap("computation_delay_periods")) {
    r.Add(Quantity::kComputationDelay, ParseDeviation(*m, false, false), "computation_delay_extra_periods");
  }
  c->random_sensor_seed = vary.GetBool("random_sensor_seed", false);
  std::sort(c->inputs.begin(), c->inputs.end(),
            [](const VariedInput& a, const VariedInput& b) { return a.slot < b.slot; });
  CheckBounds(*c, vary);
  vary.Finish();
}

std::string Resolve(const std::string& name, const std::string& base_dir) {
  if (fs::path(name).is_absolute() || base_dir.empty()) return name;
  const fs::path p = fs::path(base_dir) / name;
  return io::PathExists(p) ? p.string() : name;
}

}  // namespace

SweepConfig ParseSweepConfig(const YAML::Node& root, const std::string& file, const std::string& base_dir) {
  io::YamlMap m(root, file, "");
  SweepConfig c;
  c.source = file;
  if (m.GetString("schema", kSweepSchema) != kSweepSchema) {
    m.Fail("schema", std::string("expected '") + kSweepSchema + "'");
  }
  c.seed = m.GetUint64("seed", 1);
  c.samples = m.GetInt("samples", 1000);
  if (c.samples < 1) m.Fail("samples", "must be >= 1");
  const YAML::Node list = m.GetSequence("scenarios");
  if (!list.IsSequence() || list.size() == 0)
    m.Fail("scenarios", "expected a non-empty list of scenario names or files");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string field = "scenarios[" + std::to_string(i) + "]";
    if (!list[i].IsScalar()) m.FailAt(list[i], field, "expected a built-in scenario name or a file");
    const std::string name = list[i].as<std::string>();
    c.scenarios.push_back(io::ReadScenario(Resolve(name, base_dir)));
    c.scenario_names.push_back(name);
  }
  if (m.Has("gains")) c.gains = io::ReadGainsFile(Resolve(m.GetString("gains"), base_dir)).gains;
  if (auto v = m.GetOptionalMap("vary")) ParseVary(*v, &c);
  if (auto l = m.GetOptionalMap("limits")) c.limits = io::ParseValidationLimits(*l);
  m.Finish();
  return c;
}

SweepConfig ReadSweepConfig(const std::string& path_or_name) {
  if (io::IsRegularFile(path_or_name)) {
    return ParseSweepConfig(io::LoadYamlFile(path_or_name), path_or_name,
                            fs::path(path_or_name).parent_path().string());
  }
  if (auto text = io::EmbeddedFile("sweeps", path_or_name)) {
    const std::string name = "<built-in sweep " + path_or_name + ">";
    return ParseSweepConfig(io::LoadYamlString(*text, name), name, "");
  }
  throw io::InputError(path_or_name, 0, "", io::NotAFileReason(path_or_name) + ", and not a built-in sweep (default)");
}

}  // namespace quadsmc::sweep
