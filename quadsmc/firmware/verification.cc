#include "quadsmc/firmware/verification.h"

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <variant>

#include "quadsmc/core/closed_loop.h"
#include "quadsmc/core/estimation/estimated_state_controller.h"
#include "quadsmc/firmware/rounded_input_cascade.h"
#include "quadsmc/firmware/sil_controller.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::firmware {
namespace {

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

// Member-wise exact equality of the C controller's parameter parts: the firmware would run with the same
// values (== on each member; a byte comparison would also compare any padding and tell +0 from -0).
// The size checks make a member added to the C structs fail to compile here until it is compared too.
static_assert(sizeof(quadsmc_timing_params) == 3 * sizeof(float) + 2 * sizeof(int));
static_assert(sizeof(quadsmc_vehicle_params) == 18 * sizeof(float) + sizeof(int));
template <std::size_t N>
bool SameValues(const float (&a)[N], const float (&b)[N]) {
  for (std::size_t i = 0; i < N; ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

bool SameTiming(const quadsmc_timing_params& a, const quadsmc_timing_params& b) {
  return a.outer_rate_hz == b.outer_rate_hz && a.inner_rate_hz == b.inner_rate_hz &&
         a.rate_filter_time_constant_s == b.rate_filter_time_constant_s && a.rate_source == b.rate_source &&
         a.propagate_attitude_reference == b.propagate_attitude_reference;
}

bool SameVehicle(const quadsmc_vehicle_params& a, const quadsmc_vehicle_params& b) {
  for (int r = 0; r < 3; ++r) {
    if (!SameValues(a.inertia_B_kgm2[r], b.inertia_B_kgm2[r])) return false;
  }
  return a.mass_kg == b.mass_kg && SameValues(a.drag_Ns_per_m, b.drag_Ns_per_m) && a.gravity_mps2 == b.gravity_mps2 &&
         a.arm_length_m == b.arm_length_m && a.yaw_moment_per_thrust_m == b.yaw_moment_per_thrust_m &&
         a.motor_limits_enabled == b.motor_limits_enabled && a.motor_thrust_min_N == b.motor_thrust_min_N &&
         a.motor_thrust_max_N == b.motor_thrust_max_N;
}

}  // namespace

const std::vector<std::string>& DefaultValidationScenarios() {
  static const std::vector<std::string> k = {"helix", "circle", "rectangle", "helix_case1", "helix_case2"};
  return k;
}

bool VerificationReport::passed() const {
  if (!problems.empty()) return false;
  for (const auto& s : scenarios) {
    if (!s.passed) return false;
  }
  return !scenarios.empty();
}

std::string VerificationReport::Summary() const {
  std::ostringstream o;
  if (passed()) {
    o << "passed on";
    for (std::size_t i = 0; i < scenarios.size(); ++i) o << (i ? ", " : " ") << scenarios[i].scenario;
    return o.str();
  }
  bool first = true;
  for (const auto& p : problems) {
    o << (first ? "" : "; ") << p;
    first = false;
  }
  for (const auto& s : scenarios) {
    for (const auto& p : s.problems) {
      o << (first ? "" : "; ") << s.scenario << ": " << p;
      first = false;
    }
  }
  return o.str();
}

namespace {

// A scenario file or built-in name from a validation entry.
Scenario ReadNamed(const std::string& name, const std::string& gains_file, const YAML::Node& at,
                   const std::string& field) {
  try {
    return io::ReadScenario(name);
  } catch (const io::InputError& e) {
    // The gains file's entry is the place to fix when the name itself is unknown.
    if (e.file() == name && e.line() == 0) throw io::InputError(gains_file, at.Mark().line + 1, field, e.what());
    throw;
  }
}

// Flies `fc` on `sc`: on the plant state, or behind the scenario's sensors and
// estimators for `state: estimated` (what core's Simulate does for the C++ cascade).
template <class FlightController>
SimulationResult Fly(const Scenario& sc, const FlightController& fc, const SimulationOptions& o) {
  if (sc.state == StateSource::kEstimated) {
    return SimulateClosedLoop(
        sc, EstimatedStateController<FlightController>(fc, sc.estimation, sc.vehicle.gravity_mps2), o);
  }
  return SimulateClosedLoop(sc, fc, o);
}

SmcController LawFor(const SmcGains& g, const NominalModel& m) { return SmcController(g, m); }
PdController LawFor(const PdGains& g, const NominalModel& m) { return PdController(g, m); }
PidController LawFor(const PidGains& g, const NominalModel& m) { return PidController(g, m); }

struct CppRuns {
  SimulationResult plain;    ///< the C++ cascade
  SimulationResult rounded;  ///< the same on float32-rounded inputs
};

// The C++ reference runs of `law` on `sc`.
template <class Law>
CppRuns FlyCpp(const Scenario& sc, const Law& law, const SimulationOptions& o) {
  const CascadeController<Law> cascade(law, CascadeSettingsOf(sc));
  return CppRuns{Fly(sc, cascade, o), Fly(sc, RoundedInputCascade(cascade), o)};
}

// One entry of `validation.scenarios`: a name, {scenario: NAME} / {name: NAME}, or an inline scenario map.
void ReadValidationEntry(const YAML::Node& e, const std::string& field, const std::string& gains_file,
                         const std::string& base_dir, ValidationSet* set) {
  if (e.IsScalar()) {
    set->names.push_back(e.Scalar());
    set->scenarios.push_back(ReadNamed(e.Scalar(), gains_file, e, field));
  } else if (e.IsMap() && e["scenario"] && e["scenario"].IsMap()) {
    // Inline, as the tuner writes its held-out scenarios; its gains (if any) are replaced later.
    Scenario sc = io::ParseScenario(e["scenario"], gains_file, base_dir, field + ".scenario");
    if (e["name"]) {
      if (!e["name"].IsScalar())
        throw io::InputError(gains_file, e["name"].Mark().line + 1, field + ".name", "expected a string");
      sc.name = e["name"].Scalar();
    }
    set->names.push_back(sc.name);
    set->scenarios.push_back(sc);
  } else if (e.IsMap() && (e["scenario"] || e["name"])) {
    const YAML::Node n = e["scenario"] ? e["scenario"] : e["name"];
    if (!n.IsScalar()) throw io::InputError(gains_file, n.Mark().line + 1, field, "expected a scenario name");
    set->names.push_back(n.Scalar());
    set->scenarios.push_back(ReadNamed(n.Scalar(), gains_file, n, field + ".scenario"));
  } else {
    throw io::InputError(gains_file, e.Mark().line + 1, field,
                         "expected a scenario name, a map with 'scenario' (a name or an inline scenario map)");
  }
}

// The scenarios of `validation.scenarios`, else the defaults; returns the line of each entry (0: a default).
std::vector<int> ReadValidationList(const YAML::Node& validation, const std::string& gains_file, ValidationSet* set) {
  const std::string base_dir = std::filesystem::path(gains_file).parent_path().string();
  std::vector<int> lines;
  if (validation && validation.IsMap() && validation["scenarios"]) {
    const YAML::Node seq = validation["scenarios"];
    const int line = seq.Mark().line + 1;
    if (!seq.IsSequence() || seq.size() == 0) {
      throw io::InputError(gains_file, line, "validation.scenarios", "expected a non-empty list of scenarios");
    }
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const YAML::Node e = seq[i];
      ReadValidationEntry(e, "validation.scenarios[" + std::to_string(i) + "]", gains_file, base_dir, set);
      lines.push_back(e.Mark().line + 1);
    }
  } else {
    for (const auto& name : DefaultValidationScenarios()) {
      set->names.push_back(name);
      set->scenarios.push_back(io::ReadScenario(name));
      lines.push_back(0);
    }
  }
  return lines;
}

// The vehicle the exported controller is built for: --vehicle, else the gains file's validation.vehicle, else the
// first scenario's.
void ChooseControllerVehicle(const YAML::Node& validation, const std::string& gains_file,
                             const std::optional<VehicleParams>& vehicle_override, bool declared, ValidationSet* set) {
  if (vehicle_override) {
    set->controller_vehicle = *vehicle_override;
    set->vehicle_source = "--vehicle (" + vehicle_override->name + ")";
  } else if (declared) {
    set->controller_vehicle = io::ParseVehicle(validation["vehicle"], gains_file, "validation.vehicle");
    set->vehicle_source = "the gains file's validation.vehicle (" + set->controller_vehicle.name + ")";
  } else {
    set->controller_vehicle = set->scenarios.front().vehicle;
    set->vehicle_source = "the validation scenarios' vehicle (" + set->controller_vehicle.name + ")";
  }
}

// One export serves one timing and one vehicle: each scenario gets the gains (and the --vehicle) and must match the
// first one's loop timing, and its vehicle when no controller vehicle was given.
void CheckOneExportServesAll(const ControllerGains& gains, const std::string& gains_file,
                             const std::optional<VehicleParams>& vehicle_override, bool declared,
                             const std::vector<int>& lines, ValidationSet* set) {
  const auto params = [&](const Scenario& sc) {
    return MakeControllerParams(gains, set->controller_vehicle, sc.rates, CascadeSettingsOf(sc));
  };
  const quadsmc_controller_params p0 = params(set->scenarios.front());
  for (std::size_t i = 0; i < set->scenarios.size(); ++i) {
    Scenario& sc = set->scenarios[i];
    const std::string field = lines[i] > 0 ? "validation.scenarios[" + std::to_string(i) + "]" : "validation.scenarios";
    sc.gains = gains;
    if (vehicle_override) sc.vehicle = *vehicle_override;
    if (sc.trajectory.attitude_only()) {
      throw io::InputError(gains_file, lines[i], field,
                           "scenario '" + set->names[i] + "' is attitude-only; export validates the full cascade");
    }
    const quadsmc_controller_params p = params(sc);
    if (!SameTiming(p.timing, p0.timing)) {
      throw io::InputError(gains_file, lines[i], field,
                           "scenarios '" + set->names.front() + "' and '" + set->names[i] +
                               "' differ in loop rates or attitude-reference settings; one export serves one timing");
    }
    if (!vehicle_override && !declared) {
      const quadsmc_controller_params own = MakeControllerParams(gains, sc.vehicle, sc.rates, CascadeSettingsOf(sc));
      if (!SameVehicle(own.vehicle, p0.vehicle)) {
        throw io::InputError(gains_file, lines[i], field,
                             "scenarios '" + set->names.front() + "' and '" + set->names[i] +
                                 "' differ in vehicle; one export serves one vehicle (use --vehicle, or declare the "
                                 "controller's vehicle in validation.vehicle)");
      }
    }
  }
}

}  // namespace

ValidationSet ValidationScenarios(const ControllerGains& gains, const YAML::Node& validation,
                                  const std::string& gains_file, const std::optional<VehicleParams>& vehicle_override) {
  ValidationSet set;
  const std::vector<int> lines = ReadValidationList(validation, gains_file, &set);  // for the consistency errors
  const bool declared = validation && validation.IsMap() && validation["vehicle"];
  ChooseControllerVehicle(validation, gains_file, vehicle_override, declared, &set);
  CheckOneExportServesAll(gains, gains_file, vehicle_override, declared, lines, &set);
  return set;
}

VerificationReport VerifyGains(const ControllerGains& gains, const YAML::Node& validation,
                               const std::string& gains_file, const std::optional<VehicleParams>& vehicle_override,
                               const SilTolerance& tol) {
  VerificationReport rep;
  if (validation && validation.IsMap()) {
    io::YamlMap v(validation, gains_file, "validation");
    if (v.Has("verdict")) {
      rep.tuner_verdict = v.GetChoice("verdict", {"pass", "fail"}, "pass");
      if (rep.tuner_verdict != "pass") rep.problems.push_back("the tuner's held-out verdict is '" + rep.tuner_verdict + "'");
    }
    if (auto lim = v.GetOptionalMap("limits")) rep.limits = io::ParseValidationLimits(*lim);
    // Other keys belong to the tuner (its scores, seeds, notes); export does not interpret them.
  }
  const ValidationSet set = ValidationScenarios(gains, validation, gains_file, vehicle_override);
  rep.scenario_sources = set.names;
  rep.vehicle_source = set.vehicle_source;
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  const NominalModel model = NominalModelOf(set.controller_vehicle);
  for (std::size_t i = 0; i < set.scenarios.size(); ++i) {
    const Scenario& sc = set.scenarios[i];
    ScenarioVerdict sv;
    sv.scenario = set.names[i];
    if (const std::string p = ValidateScenario(sc); !p.empty()) {
      sv.problems.push_back("invalid scenario: " + p);
      rep.scenarios.push_back(sv);
      continue;
    }
    // All three runs use the exported controller's model on the scenario's plant.
    const CppRuns runs = std::visit([&](const auto& g) { return FlyCpp(sc, LawFor(g, model), o); }, gains);
    const SimulationResult& cpp = runs.plain;
    const SimulationResult& rounded = runs.rounded;
    const SimulationResult c = Fly(
        sc, CFlightController(MakeControllerParams(gains, set.controller_vehicle, sc.rates, CascadeSettingsOf(sc))), o);
    sv.sil = CompareTrajectories(cpp, c);
    sv.rounding = CompareTrajectories(cpp, rounded);
    sv.tolerance_position_m = std::max(tol.factor * sv.rounding.max_position_m, tol.floor_position_m);
    sv.tolerance_attitude_rad = std::max(tol.factor * sv.rounding.max_attitude_rad, tol.floor_attitude_rad);
    sv.diverged = c.diverged;
    const RunMetrics& m = c.metrics;
    sv.position_rms_last_half_m = io::PositionRmsLastHalf(m);
    sv.attitude_rms_last_half = m.attitude_error_rms_last_half;
    sv.max_tilt_rad = m.max_tilt_rad;
    if (c.diverged) {
      sv.problems.push_back("the C controller diverged at t = " + Num(c.diverged_at_s) + " s (" +
                            c.divergence_reason + ")");
    } else {
      if (cpp.diverged || !sv.sil.same_length) sv.problems.push_back("the C++ and C runs end at different times");
      if (!(sv.sil.max_position_m <= sv.tolerance_position_m)) {
        sv.problems.push_back("SIL position deviation " + Num(sv.sil.max_position_m) + " m exceeds " +
                              Num(sv.tolerance_position_m) + " m");
      }
      if (!(sv.sil.max_attitude_rad <= sv.tolerance_attitude_rad)) {
        sv.problems.push_back("SIL attitude deviation " + Num(sv.sil.max_attitude_rad) + " rad exceeds " +
                              Num(sv.tolerance_attitude_rad) + " rad");
      }
      for (const std::string& p : io::LimitProblems(m, rep.limits)) sv.problems.push_back(p);
    }
    sv.passed = sv.problems.empty();
    rep.scenarios.push_back(sv);
  }
  return rep;
}

}  // namespace quadsmc::firmware
