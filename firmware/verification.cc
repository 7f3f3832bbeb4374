#include "firmware/verification.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/closed_loop.h"
#include "firmware/rounded_input_cascade.h"
#include "firmware/sil_controller.h"
#include "io/input_error.h"
#include "io/scenario_io.h"
#include "io/yaml_reader.h"

namespace quadsmc::firmware {
namespace {

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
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

std::vector<Scenario> ValidationScenarios(const SmcGains& gains, const YAML::Node& validation,
                                          const std::string& gains_file,
                                          const std::optional<VehicleParams>& vehicle_override,
                                          std::vector<std::string>* names) {
  std::vector<std::string> list;
  if (validation && validation.IsMap() && validation["scenarios"]) {
    const YAML::Node seq = validation["scenarios"];
    const int line = seq.Mark().line + 1;
    if (!seq.IsSequence() || seq.size() == 0) {
      throw io::InputError(gains_file, line, "validation.scenarios", "expected a non-empty list of scenario names");
    }
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const YAML::Node e = seq[i];
      const std::string field = "validation.scenarios[" + std::to_string(i) + "]";
      if (e.IsScalar()) {
        list.push_back(e.Scalar());
      } else if (e.IsMap() && (e["scenario"] || e["name"])) {
        const YAML::Node n = e["scenario"] ? e["scenario"] : e["name"];
        if (!n.IsScalar()) throw io::InputError(gains_file, n.Mark().line + 1, field, "expected a scenario name");
        list.push_back(n.Scalar());
      } else {
        throw io::InputError(gains_file, e.Mark().line + 1, field,
                             "expected a scenario name or a map with 'scenario'");
      }
    }
  } else {
    list = DefaultValidationScenarios();
  }
  std::vector<Scenario> out;
  for (const auto& name : list) {
    Scenario sc = io::ReadScenario(name);
    sc.gains = gains;
    if (vehicle_override) sc.vehicle = *vehicle_override;
    if (sc.trajectory.attitude_only()) {
      throw io::InputError(gains_file, 0, "validation.scenarios",
                           "scenario '" + name + "' is attitude-only; export validates the full cascade");
    }
    out.push_back(sc);
  }
  if (names) *names = list;
  return out;
}

VerificationReport VerifyGains(const SmcGains& gains, const YAML::Node& validation, const std::string& gains_file,
                               const std::optional<VehicleParams>& vehicle_override, const SilTolerance& tol) {
  VerificationReport rep;
  if (validation && validation.IsMap()) {
    io::YamlMap v(validation, gains_file, "validation");
    if (v.Has("verdict")) {
      rep.tuner_verdict = v.GetChoice("verdict", {"pass", "fail"}, "pass");
      if (rep.tuner_verdict != "pass") rep.problems.push_back("the tuner's held-out verdict is '" + rep.tuner_verdict + "'");
    }
    if (auto lim = v.GetOptionalMap("limits")) {
      rep.limits.max_position_rms_last_half_m =
          lim->GetPositive("max_position_rms_last_half_m", rep.limits.max_position_rms_last_half_m);
      rep.limits.max_attitude_rms_last_half =
          lim->GetPositive("max_attitude_rms_last_half", rep.limits.max_attitude_rms_last_half);
      rep.limits.max_tilt_rad = lim->GetPositive("max_tilt_deg", rep.limits.max_tilt_rad * 180.0 / M_PI) * M_PI / 180.0;
      lim->Finish();
    }
    // Other keys belong to the tuner (its scores, seeds, notes); export does not interpret them.
  }
  std::vector<std::string> names;
  const std::vector<Scenario> scs = ValidationScenarios(gains, validation, gains_file, vehicle_override, &names);
  rep.scenario_sources = names;
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  for (std::size_t i = 0; i < scs.size(); ++i) {
    const Scenario& sc = scs[i];
    ScenarioVerdict sv;
    sv.scenario = names[i];
    if (const std::string p = ValidateScenario(sc); !p.empty()) {
      sv.problems.push_back("invalid scenario: " + p);
      rep.scenarios.push_back(sv);
      continue;
    }
    const SimulationResult cpp = Simulate(sc, o);
    const CascadeController<SmcController> cascade(SmcController(gains, NominalModelOf(sc.vehicle)),
                                                   CascadeSettingsOf(sc));
    const SimulationResult rounded = SimulateClosedLoop(sc, RoundedInputCascade(cascade), o);
    const SimulationResult c = SimulateWithCController(sc, o);
    sv.sil = CompareTrajectories(cpp, c);
    sv.rounding = CompareTrajectories(cpp, rounded);
    sv.tolerance_position_m = std::max(tol.factor * sv.rounding.max_position_m, tol.floor_position_m);
    sv.tolerance_attitude_rad = std::max(tol.factor * sv.rounding.max_attitude_rad, tol.floor_attitude_rad);
    sv.diverged = c.diverged;
    const RunMetrics& m = c.metrics;
    sv.position_rms_last_half_m = std::hypot(m.position[0].rms_last_half, m.position[1].rms_last_half,
                                             m.position[2].rms_last_half);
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
      if (!(sv.position_rms_last_half_m <= rep.limits.max_position_rms_last_half_m)) {
        sv.problems.push_back("late position RMS " + Num(sv.position_rms_last_half_m) + " m exceeds " +
                              Num(rep.limits.max_position_rms_last_half_m) + " m");
      }
      if (!(sv.attitude_rms_last_half <= rep.limits.max_attitude_rms_last_half)) {
        sv.problems.push_back("late attitude error RMS " + Num(sv.attitude_rms_last_half) + " exceeds " +
                              Num(rep.limits.max_attitude_rms_last_half) + " (limit cycle?)");
      }
      if (!(sv.max_tilt_rad <= rep.limits.max_tilt_rad)) {
        sv.problems.push_back("max tilt " + Num(sv.max_tilt_rad * 180.0 / M_PI) + " deg exceeds " +
                              Num(rep.limits.max_tilt_rad * 180.0 / M_PI) + " deg");
      }
    }
    sv.passed = sv.problems.empty();
    rep.scenarios.push_back(sv);
  }
  return rep;
}

}  // namespace quadsmc::firmware
