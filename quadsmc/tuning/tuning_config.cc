#include "quadsmc/tuning/tuning_config.h"

#include <filesystem>
#include <sstream>

#include "quadsmc/io/calibration_file.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sha256.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"
#include "quadsmc/tuning/calibrated_sensors.h"
#include "quadsmc/tuning/history.h"

namespace quadsmc::tuning {

namespace {

namespace fs = std::filesystem;

std::string Resolve(const std::string& base_dir, const std::string& p) {
  if (base_dir.empty() || fs::path(p).is_absolute() || !io::PathExists(fs::path(base_dir) / p)) return p;
  return (fs::path(base_dir) / p).string();
}

std::string Indexed(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

ControllerGains ReadGains(io::YamlMap& m, const std::string& key, const std::string& fallback, const std::string& base,
                          std::string* name) {
  *name = m.GetString(key, fallback);
  try {
    return io::ReadGainsFile(Resolve(base, *name)).gains;
  } catch (const io::InputError& e) {
    m.Fail(key, std::string("cannot read gains: ") + e.what());
  }
}

std::vector<GainParameter> ParseParameters(io::YamlMap& root, const std::string& key, const std::string& kind) {
  const YAML::Node seq = root.GetSequence(key);
  if (!seq.IsSequence() || seq.size() == 0) root.Fail(key, "expected a non-empty list of gains to tune");
  std::vector<GainParameter> out;
  const std::vector<std::string> names = GainNames(kind);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    io::YamlMap m(seq[i], root.file(), Indexed(root.FieldPath(key), i));
    GainParameter p;
    p.gain = m.GetString("gain");
    if (std::find(names.begin(), names.end(), p.gain) == names.end()) {
      std::string list;
      for (const auto& n : names) {
        if (!list.empty()) list += ", ";
        list += n;
      }
      // Built once, just before the parser stops: the temporaries cost nothing that matters.
      // NOLINTNEXTLINE(performance-inefficient-string-concatenation)
      m.Fail("gain", "unknown gain '" + p.gain + "' for the " + kind + " controller (known: " + list + ")");
    }
    const std::string axes = m.GetString("axes", "all");
    if (!ParseAxisSet(axes, &p.axes)) m.Fail("axes", "expected all, xy (roll_pitch), x, y or z, got '" + axes + "'");
    if (IsScalarGain(p.gain) && p.axes != AxisSet::kAll) m.Fail("axes", p.gain + " is a scalar; use 'all'");
    p.log_scale = m.GetChoice("scale", {"log", "linear"}, "log") == "log";
    p.lower = m.GetDouble("lower");
    p.upper = m.GetDouble("upper");
    if (p.log_scale && !(p.lower > 0.0)) m.Fail("lower", "a log-scale bound must be > 0");
    if (!(p.lower < p.upper)) {
      m.Fail("lower",
             "lower bound " + std::to_string(p.lower) + " is not below upper bound " + std::to_string(p.upper));
    }
    for (const GainParameter& q : out) {
      const bool overlap =
          q.gain == p.gain && (q.axes == AxisSet::kAll || p.axes == AxisSet::kAll || q.axes == p.axes ||
                               (q.axes == AxisSet::kXY && (p.axes == AxisSet::kX || p.axes == AxisSet::kY)) ||
                               (p.axes == AxisSet::kXY && (q.axes == AxisSet::kX || q.axes == AxisSet::kY)));
      if (overlap) m.Fail("axes", p.Label() + " overlaps " + q.Label() + ": an axis is tuned twice");
    }
    m.Finish();
    out.push_back(p);
  }
  return out;
}

StageSettings ParseStage(io::YamlMap& m) {
  StageSettings st;
  st.algorithm = m.GetString("algorithm");
  if (!IsKnownAlgorithm(st.algorithm)) {
    m.Fail("algorithm", "unknown NLopt algorithm '" + st.algorithm +
                            "' (e.g. GN_CRS2_LM, GN_ISRES, LN_BOBYQA, LN_SBPLX, LN_COBYLA)");
  }
  if (NeedsGradient(st.algorithm))
    m.Fail("algorithm", st.algorithm + " needs gradients; use a derivative-free LN_ or GN_ algorithm");
  if (st.algorithm.find("AUGLAG") != std::string::npos || st.algorithm.find("MLSL") != std::string::npos) {
    m.Fail("algorithm", st.algorithm + " needs a subsidiary optimizer, which the tuner does not configure");
  }
  st.max_evaluations = m.GetInt("max_evaluations", st.max_evaluations);
  if (st.max_evaluations < 1) m.Fail("max_evaluations", "must be >= 1");
  st.max_time_s = m.GetNonNegative("max_time_s", 0.0);
  st.xtol_rel = m.GetNonNegative("xtol_rel", st.xtol_rel);
  st.ftol_rel = m.GetNonNegative("ftol_rel", st.ftol_rel);
  st.population = m.GetInt("population", 0);
  if (st.population < 0) m.Fail("population", "must be >= 0");
  st.initial_step = m.GetNonNegative("initial_step", 0.0);
  if (st.initial_step > 1.0) m.Fail("initial_step", "is a fraction of the box; must be <= 1");
  m.Finish();
  return st;
}

SearchSettings ParseSearch(io::YamlMap& m, int* threads) {
  SearchSettings s;
  s.seed = static_cast<std::uint64_t>(m.GetInt("seed", 1));
  s.max_time_s = m.GetNonNegative("max_time_s", 0.0);
  if (threads) {
    *threads = m.GetInt("threads", 0);
    if (*threads < 0) m.Fail("threads", "must be >= 0 (0: all cores)");
  }
  s.restarts = m.GetInt("restarts", s.restarts);
  if (s.restarts < 0) m.Fail("restarts", "must be >= 0");
  s.restart_distance = m.GetNonNegative("restart_distance", s.restart_distance);
  if (s.restart_distance > 1.0) m.Fail("restart_distance", "is a fraction of the box; must be <= 1");
  s.convergence_tolerance = m.GetPositive("convergence_tolerance", s.convergence_tolerance);
  if (s.convergence_tolerance >= 1.0) m.Fail("convergence_tolerance", "is a share of the cost; must be < 1");
  s.convergence_rounds = m.GetInt("convergence_rounds", s.convergence_rounds);
  if (s.convergence_rounds < 0) m.Fail("convergence_rounds", "must be >= 0");
  const YAML::Node seq = m.GetSequence("stages");
  if (!seq.IsSequence() || seq.size() == 0)
    m.Fail("stages", "expected a non-empty list of {algorithm, max_evaluations}");
  for (std::size_t i = 0; i < seq.size(); ++i) {
    io::YamlMap st(seq[i], m.file(), Indexed(m.FieldPath("stages"), i));
    s.stages.push_back(ParseStage(st));
  }
  m.Finish();
  return s;
}

TrajectoryCase ParseTrajectoryCase(io::YamlMap& m, const std::string& base) {
  TrajectoryCase tc;
  if (m.Has("scenario")) {
    const std::string ref = m.GetString("scenario");
    Scenario s;
    try {
      s = io::ReadScenario(Resolve(base, ref));
    } catch (const io::InputError& e) {
      m.Fail("scenario", std::string("cannot read scenario: ") + e.what());
    }
    tc.name = m.GetString("name", s.name);
    tc.trajectory = s.trajectory;
    tc.initial_state = s.initial_state;
    tc.duration_s = m.GetPositive("duration_s", s.duration_s);
    tc.state = s.state;
    tc.estimation = s.estimation;
    if (m.Has("seeds")) {
      if (s.state != StateSource::kEstimated) m.Fail("seeds", "only a `state: estimated` scenario has sensor seeds");
      const YAML::Node seq = m.GetSequence("seeds");
      if (!seq.IsSequence() || seq.size() == 0) m.Fail("seeds", "expected a non-empty list of integers >= 0");
      for (std::size_t i = 0; i < seq.size(); ++i) {
        long long v = -1;
        try {
          v = seq[i].as<long long>();
        } catch (const YAML::Exception&) {
        }
        if (v < 0) m.Fail("seeds", "entry " + std::to_string(i) + ": expected an integer >= 0");
        tc.seeds.push_back(static_cast<std::uint64_t>(v));
      }
    }
  } else {
    tc.trajectory = io::ParseTrajectory(m.GetMap("trajectory").node(), m.file(), m.FieldPath("trajectory"), base);
    tc.name = m.GetString("name", tc.trajectory.name().empty() ? "trajectory" : tc.trajectory.name());
    tc.initial_state.p_WB = m.GetVec3("initial_position_m", Vec3d::Zero());
    tc.duration_s = m.GetPositive("duration_s", 20.0);
  }
  m.Finish();
  return tc;
}

// A calibration read for the tuning: the file as given and what it holds.
struct CalibrationInput {
  std::string path;
  io::CalibrationFile file;
};

// The file is recorded by its name and hash only: gains.yaml and the firmware
// header it feeds carry none of the user's directories.
InputProvenance ProvenanceOf(const std::string& kind, const std::string& as_given, const std::string& resolved) {
  const std::optional<std::string> bytes = io::InputFileBytes(kind, resolved);
  return {std::filesystem::path(as_given).filename().string(), bytes ? io::Sha256Hex(*bytes) : ""};
}

// The 1-based line of `key` in a YAML file (1 when it cannot be found): the
// line an error about that section of a calibration points at.
int LineOfKey(const std::string& path, const std::string& key) {
  try {
    const YAML::Node root = io::LoadYamlFile(path);
    if (root.IsMap() && root[key]) return root[key].Mark().line + 1;
  } catch (const std::exception&) {
  }
  return 1;
}

// The calibrated sensors of an estimated-state trajectory; a calibration that
// makes the spec invalid (too few anchors, say) is an error of the calibration file.
void ApplyCalibration(const CalibrationInput& cal, TrajectoryCase* tc) {
  tc->estimation = WithCalibration(tc->estimation, cal.file);
  const std::string problem = ValidateEstimation(tc->estimation);
  if (problem.empty()) return;
  const std::string field = CalibrationFieldOf(problem);
  throw io::InputError(cal.path, LineOfKey(cal.path, field), field.empty() ? "calibration" : field,
                       "applied to trajectory '" + tc->name + "': " + problem);
}

ScenarioSetSpec ParseSet(io::YamlMap& m, const ScenarioSetSpec& base_spec, const std::string& base,
                         const std::optional<CalibrationInput>& cal, int* calibrated) {
  ScenarioSetSpec spec = base_spec;
  const YAML::Node trajs = m.GetSequence("trajectories");
  if (!trajs.IsSequence() || trajs.size() == 0) m.Fail("trajectories", "expected a non-empty list");
  for (std::size_t i = 0; i < trajs.size(); ++i) {
    io::YamlMap t(trajs[i], m.file(), Indexed(m.FieldPath("trajectories"), i));
    spec.trajectories.push_back(ParseTrajectoryCase(t, base));
    if (cal && spec.trajectories.back().state == StateSource::kEstimated) {
      ApplyCalibration(*cal, &spec.trajectories.back());
      ++*calibrated;
    }
    const TrajectoryCase& tc = spec.trajectories.back();
    // The estimated-state loop runs one IMU sample per inner step and one UWB
    // slot per outer step: the referenced scenario's sensors must match the
    // set's rates.
    if (tc.state == StateSource::kEstimated &&
        (tc.estimation.imu.rate_hz != spec.rates.inner_hz || tc.estimation.uwb.rate_hz != spec.rates.outer_hz)) {
      t.Fail("scenario", "its IMU/UWB rates (" + std::to_string(tc.estimation.imu.rate_hz) + " / " +
                             std::to_string(tc.estimation.uwb.rate_hz) + " Hz) must equal rates.inner_hz/outer_hz");
    }
  }
  if (m.Has("cases")) {
    const YAML::Node cases = m.GetSequence("cases");
    if (!cases.IsSequence()) m.Fail("cases", "expected a list");
    for (std::size_t i = 0; i < cases.size(); ++i) {
      io::YamlMap c(cases[i], m.file(), Indexed(m.FieldPath("cases"), i));
      DisturbanceCase dc;
      dc.name = c.GetString("name");
      if (c.Has("disturbances")) {
        dc.disturbances = io::ParseDisturbances(c.GetSequence("disturbances"), m.file(), c.FieldPath("disturbances"));
      }
      c.Finish();
      spec.cases.push_back(dc);
    }
  }
  if (auto mc = m.GetOptionalMap("monte_carlo")) {
    spec.monte_carlo.samples = mc->GetInt("samples", 0);
    if (spec.monte_carlo.samples < 0) mc->Fail("samples", "must be >= 0");
    spec.monte_carlo.include_nominal = mc->GetBool("include_nominal", true);
    spec.monte_carlo.seed = static_cast<std::uint64_t>(mc->GetInt("seed", 1));
    spec.monte_carlo.mass_pct = mc->GetNonNegative("mass_pct", 0.0);
    spec.monte_carlo.inertia_pct = mc->GetNonNegative("inertia_pct", 0.0);
    spec.monte_carlo.drag_pct = mc->GetNonNegative("drag_pct", 0.0);
    spec.monte_carlo.motor_limit_pct = mc->GetNonNegative("motor_limit_pct", 0.0);
    spec.monte_carlo.motor_time_constant_pct = mc->GetNonNegative("motor_time_constant_pct", 0.0);
    if (spec.monte_carlo.motor_time_constant_pct >= 100.0) mc->Fail("motor_time_constant_pct", "must be < 100");
    spec.monte_carlo.computation_delay_extra_periods = mc->GetInt("computation_delay_extra_periods", 0);
    if (spec.monte_carlo.computation_delay_extra_periods < 0 ||
        spec.monte_carlo.computation_delay_extra_periods > 100) {
      mc->Fail("computation_delay_extra_periods", "must be in [0, 100]");
    }
    for (const char* k : {"mass_pct", "inertia_pct", "drag_pct", "motor_limit_pct"}) {
      if (mc->GetDouble(k, 0.0) >= 100.0) mc->Fail(k, "must be below 100 %");
    }
    mc->Finish();
  }
  m.Finish();
  return spec;
}

// The vehicle every scenario flies: the command line's file, else the config's key.
VehicleParams ReadVehicleInput(io::YamlMap& root, const std::string& base, const TuningInputs& inputs,
                               InputProvenance* provenance) {
  // A file given on the command line replaces the key; its errors are its own
  // (file:line of that file), a key's errors name the config's line.
  const std::string config_vehicle = root.GetString("vehicle", "paper_table1");
  if (!inputs.vehicle.empty()) {
    VehicleParams vehicle = io::ReadVehicle(inputs.vehicle);
    *provenance = ProvenanceOf("vehicles", inputs.vehicle, inputs.vehicle);
    return vehicle;
  }
  VehicleParams vehicle;
  try {
    vehicle = io::ReadVehicle(Resolve(base, config_vehicle));
  } catch (const io::InputError& e) {
    root.Fail("vehicle", std::string("cannot read vehicle: ") + e.what());
  }
  *provenance = ProvenanceOf("vehicles", config_vehicle, Resolve(base, config_vehicle));
  return vehicle;
}

// The calibration applied to estimated-state scenarios, if any: the command line's file, else the config's key.
std::optional<CalibrationInput> ReadCalibrationInput(io::YamlMap& root, const std::string& base,
                                                     const TuningInputs& inputs,
                                                     std::optional<InputProvenance>* provenance) {
  std::optional<CalibrationInput> cal;
  const std::string config_calibration = root.Has("calibration") ? root.GetString("calibration") : "";
  if (root.Has("calibration") && config_calibration.empty()) root.Fail("calibration", "expected a calibration file");
  if (!inputs.calibration.empty()) {
    cal = CalibrationInput{inputs.calibration, io::ReadCalibrationFile(inputs.calibration)};
    *provenance = ProvenanceOf("calibration", inputs.calibration, inputs.calibration);
  } else if (!config_calibration.empty()) {
    const std::string resolved = Resolve(base, config_calibration);
    try {
      cal = CalibrationInput{resolved, io::ReadCalibrationFile(resolved)};
    } catch (const io::InputError& e) {
      root.Fail("calibration", std::string("cannot read calibration: ") + e.what());
    }
    *provenance = ProvenanceOf("calibration", config_calibration, resolved);
  }
  return cal;
}

void ParseRates(io::YamlMap& root, LoopRates* rates) {
  if (auto r = root.GetOptionalMap("rates")) {
    rates->outer_hz = r->GetPositive("outer_hz", rates->outer_hz);
    rates->inner_hz = r->GetPositive("inner_hz", rates->inner_hz);
    rates->substeps = r->GetInt("substeps", 1);
    r->Finish();
  }
}

void ParseDivergence(io::YamlMap& root, DivergenceLimits* divergence) {
  if (auto d = root.GetOptionalMap("divergence")) {
    divergence->max_tilt_rad = d->GetPositive("max_tilt_deg", 150.0) * M_PI / 180.0;
    divergence->max_position_error_m = d->GetPositive("max_position_error_m", divergence->max_position_error_m);
    divergence->max_angular_rate_radps = d->GetPositive("max_angular_rate_radps", divergence->max_angular_rate_radps);
    d->Finish();
  }
}

void ParseCostWeights(io::YamlMap& m, CostWeights* cw) {
  if (auto w = m.GetOptionalMap("weights")) {
    cw->position = w->GetNonNegative("position", cw->position);
    cw->attitude = w->GetNonNegative("attitude", cw->attitude);
    cw->effort = w->GetNonNegative("effort", cw->effort);
    cw->chattering = w->GetNonNegative("chattering", cw->chattering);
    cw->saturation = w->GetNonNegative("saturation", cw->saturation);
    cw->settling = w->GetNonNegative("settling", cw->settling);
    cw->late = w->GetNonNegative("late", cw->late);
    w->Finish();
  }
}

void ParseCostFloors(io::YamlMap& m, NormalisationFloors* nf) {
  if (auto f = m.GetOptionalMap("floors")) {
    nf->position = f->GetPositive("position", nf->position);
    nf->attitude = f->GetPositive("attitude", nf->attitude);
    nf->late_position_m = f->GetPositive("late_position_m", nf->late_position_m);
    nf->late_attitude = f->GetPositive("late_attitude", nf->late_attitude);
    f->Finish();
  }
}

void ParseCost(io::YamlMap& root, CostSettings* cost) {
  if (auto m = root.GetOptionalMap("cost")) {
    cost->tracking = m->GetChoice("tracking", {"iae", "ise"}, "iae") == "iae" ? TrackingNorm::kIae : TrackingNorm::kIse;
    const std::string agg = m->GetChoice("aggregate", {"mean", "worst", "cvar"}, "mean");
    cost->aggregation = agg == "mean" ? Aggregation::kMean : agg == "worst" ? Aggregation::kWorst : Aggregation::kCvar;
    cost->cvar_alpha = m->GetDouble("cvar_alpha", cost->cvar_alpha);
    if (!(cost->cvar_alpha >= 0.0 && cost->cvar_alpha < 1.0)) m->Fail("cvar_alpha", "must be in [0, 1)");
    cost->divergence_penalty = m->GetPositive("divergence_penalty", cost->divergence_penalty);
    ParseCostWeights(*m, &cost->weights);
    ParseCostFloors(*m, &cost->floors);
    m->Finish();
  }
}

void ParseConstraints(io::YamlMap& root, ConstraintSettings* constraints) {
  if (auto m = root.GetOptionalMap("constraints")) {
    constraints->mode =
        m->GetChoice("mode", {"auto", "penalty"}, "auto") == "auto" ? ConstraintMode::kAuto : ConstraintMode::kPenalty;
    constraints->penalty_weight = m->GetPositive("penalty_weight", constraints->penalty_weight);
    const std::pair<const char*, ConstraintKind> kinds[] = {{"max_tilt_deg", ConstraintKind::kMaxTilt},
                                                            {"max_thrust_ratio", ConstraintKind::kMaxThrust},
                                                            {"max_moment_Nm", ConstraintKind::kMaxMoment},
                                                            {"max_saturation_share", ConstraintKind::kMaxSaturation},
                                                            {"max_overshoot_m", ConstraintKind::kMaxOvershoot}};
    for (const auto& [key, kind] : kinds) {
      if (!m->Has(key)) {
        m->Ignore(key);
        continue;
      }
      double limit = m->GetPositive(key);
      if (kind == ConstraintKind::kMaxTilt) limit *= M_PI / 180.0;
      constraints->limits.push_back({kind, limit});
    }
    m->Finish();
  }
}

// The bound every controller's outer law flies with (start, reference and every contender): the tilt cone in
// degrees, the thrust in multiples of the vehicle's weight (as the constraints give it).
void ParseThrustBound(io::YamlMap& root, const VehicleParams& vehicle, ThrustVectorBound* thrust_bound) {
  if (auto b = root.GetOptionalMap("thrust_bound")) {
    ThrustVectorBound bound;
    if (b->Has("max_tilt_deg")) {
      const double deg = b->GetDouble("max_tilt_deg");
      if (!(deg > 0.0 && deg < 90.0)) b->Fail("max_tilt_deg", "must be in (0, 90)");
      bound.max_tilt_rad = deg * M_PI / 180.0;
    }
    if (b->Has("max_thrust_ratio")) {
      bound.max_thrust_N = b->GetPositive("max_thrust_ratio") * vehicle.mass_kg * vehicle.gravity_mps2;
    }
    b->Finish();
    *thrust_bound = bound;
  }
}

void ParseReport(io::YamlMap& root, TuningConfig* c) {
  if (auto r = root.GetOptionalMap("report")) {
    c->sensitivity = r->GetBool("sensitivity", true);
    c->sensitivity_step = r->GetPositive("sensitivity_step", 0.1);
    if (c->sensitivity_step >= 1.0) r->Fail("sensitivity_step", "is a fraction; must be < 1");
    c->plots = r->GetBool("plots", true);
    r->Finish();
  }
}

// `compare`: the contenders, each a controller other than the main tuning's and not named twice.
void ParseCompare(io::YamlMap& root, const std::string& controller, const std::string& base,
                  ComparisonConfig* compare) {
  if (auto p = root.GetOptionalMap("compare")) {
    compare->enabled = p->GetBool("enabled", true);
    compare->searches = p->GetInt("searches", compare->searches);
    if (compare->searches < 1) p->Fail("searches", "must be >= 1");
    const YAML::Node seq = p->GetSequence("contenders");
    if (!seq.IsSequence()) p->Fail("contenders", "expected a list of {start_gains, parameters}");
    for (std::size_t i = 0; i < seq.size(); ++i) {
      io::YamlMap m(seq[i], p->file(), Indexed(p->FieldPath("contenders"), i));
      ContenderConfig k;
      k.start = ReadGains(m, "start_gains", "", base, &k.start_name);
      k.controller = io::ControllerName(k.start);
      if (k.controller == controller)
        m.Fail("start_gains",
               "are " + controller + " gains, the main tuning's controller; a contender is another controller");
      for (const ContenderConfig& q : compare->contenders) {
        if (q.controller == k.controller) m.Fail("start_gains", "a second " + k.controller + " contender");
      }
      k.parameters = ParseParameters(m, "parameters", k.controller);
      m.Finish();
      compare->contenders.push_back(std::move(k));
    }
    p->Finish();
  }
}

}  // namespace

TuningConfig ParseTuningConfig(const std::string& text, const std::string& file, const std::string& base,
                               const TuningInputs& inputs) {
  TuningConfig c;
  c.source = file;
  c.hash = Fnv1a64(text);
  io::YamlMap root(io::LoadYamlString(text, file), file, "");
  const std::string schema = root.GetString("schema", kTuningSchema);
  if (schema != kTuningSchema)
    root.Fail("schema", "unsupported schema '" + schema + "' (this version reads " + kTuningSchema + ")");
  c.name = root.GetString("name", fs::path(file).stem().string());
  c.start = ReadGains(root, "start_gains", "paper_smc", base, &c.start_name);
  const std::string controller = io::ControllerName(c.start);
  if (root.Has("normalise_by")) {
    c.reference = ReadGains(root, "normalise_by", "", base, &c.reference_name);
  } else {
    c.reference = c.start;
    c.reference_name = c.start_name;
  }

  ScenarioSetSpec base_spec;
  base_spec.vehicle = ReadVehicleInput(root, base, inputs, &c.vehicle_input);
  const std::optional<CalibrationInput> cal = ReadCalibrationInput(root, base, inputs, &c.calibration_input);
  if (!inputs.vehicle.empty() || !inputs.calibration.empty()) {
    // A resumed history must belong to the same inputs, not only the same text.
    c.hash = Fnv1a64(text + "\n--vehicle " + c.vehicle_input.sha256 + "\n--calibration " +
                     (c.calibration_input ? c.calibration_input->sha256 : std::string("none")));
  }
  ParseRates(root, &base_spec.rates);
  ParseDivergence(root, &base_spec.divergence);
  c.parameters = ParseParameters(root, "parameters", controller);
  {
    io::YamlMap t = root.GetMap("training");
    c.training = ParseSet(t, base_spec, base, cal, &c.calibrated_trajectories);
  }
  if (auto v = root.GetOptionalMap("validation")) {
    if (auto lim = v->GetOptionalMap("limits")) c.validation_limits = io::ParseValidationLimits(*lim);
    c.validation = ParseSet(*v, base_spec, base, cal, &c.calibrated_trajectories);
  }
  ParseCost(root, &c.cost);
  ParseConstraints(root, &c.constraints);
  {
    io::YamlMap s = root.GetMap("search");
    c.search = ParseSearch(s, &c.threads);
  }
  ParseThrustBound(root, base_spec.vehicle, &c.thrust_bound);
  c.search.penalty_weight = c.constraints.penalty_weight;
  c.search.use_nlopt_constraints = c.constraints.mode == ConstraintMode::kAuto;
  ParseReport(root, &c);
  ParseCompare(root, controller, base, &c.compare);
  if (c.thrust_bound.Active()) {
    c.start = WithThrustBound(c.start, c.thrust_bound);
    c.reference = WithThrustBound(c.reference, c.thrust_bound);
    for (ContenderConfig& k : c.compare.contenders) k.start = WithThrustBound(k.start, c.thrust_bound);
  }
  root.Finish();
  return c;
}

TuningConfig ReadTuningConfig(const std::string& path, const TuningInputs& inputs) {
  if (path.empty()) {
    const auto text = io::EmbeddedFile("tuning", "default");
    if (!text) throw std::runtime_error("the embedded tuning default is missing (data/tuning/default.yaml)");
    return ParseTuningConfig(*text, "<built-in tuning default>", "", inputs);
  }
  if (!io::PathExists(path)) {
    if (const auto text = io::EmbeddedFile("tuning", path))
      return ParseTuningConfig(*text, "<built-in tuning " + path + ">", "", inputs);
  }
  if (!io::PathExists(path)) {
    throw io::InputError(
        path, 0, "", "no such file, and not a built-in tuning config (default, smc_vs_pd, realistic, estimated_state)");
  }
  return ParseTuningConfig(io::ReadTextFile(path), path, fs::path(path).parent_path().string(), inputs);
}

}  // namespace quadsmc::tuning
