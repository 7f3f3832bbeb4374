// What `quadsmc export` checks before it writes anything: the C controller
// (of the gains' kind: SMC, PD or PID) flies the gains file's validation
// scenarios in software-in-the-loop, tracks the C++ cascade within a
// float32-derived tolerance, and meets the verdict.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "quadsmc/core/scenario.h"
#include "quadsmc/firmware/trajectory_compare.h"
#include "quadsmc/io/validation_limits.h"

namespace quadsmc::firmware {

/// Verdict limits on the C controller's run of each scenario (docs/export.md):
/// the gains file's `validation.limits`, as the tuner writes them.
using VerdictLimits = io::ValidationLimits;

/// SIL agreement: the C run must stay within `factor` times the deviation that
/// rounding the C++ controller's inputs to float32 causes on the same
/// scenario, and never less than the floors (docs/export.md, "SIL tolerance").
struct SilTolerance {
  double factor{100.0};
  double floor_position_m{1e-6};
  double floor_attitude_rad{1e-5};
};

/// The built-in scenarios used when the gains file names none.
const std::vector<std::string>& DefaultValidationScenarios();

struct ScenarioVerdict {
  std::string scenario;
  bool passed{false};
  std::vector<std::string> problems;  ///< empty when passed
  bool diverged{false};
  double position_rms_last_half_m{0.0};
  double attitude_rms_last_half{0.0};
  double max_tilt_rad{0.0};
  TrajectoryDeviation sil;        ///< C vs C++
  TrajectoryDeviation rounding;   ///< C++ on float32-rounded inputs vs C++
  double tolerance_position_m{0.0};
  double tolerance_attitude_rad{0.0};
};

struct VerificationReport {
  std::vector<std::string> scenario_sources;  ///< the scenarios' names, in the order flown
  std::string vehicle_source;                 ///< where the exported controller's vehicle came from
  std::string tuner_verdict;                  ///< validation.verdict, "" when absent
  std::vector<std::string> problems;          ///< file-level problems (the tuner's verdict)
  std::vector<ScenarioVerdict> scenarios;
  VerdictLimits limits;
  bool passed() const;
  /// One line: "passed on helix, circle" or the first problems, ';'-separated.
  std::string Summary() const;
};

/// What a verification flies, with the exported gains in place.
struct ValidationSet {
  std::vector<std::string> names;   ///< one per scenario: its name or the entry's `name`
  std::vector<Scenario> scenarios;  ///< the plants: each scenario's own vehicle
  /// The exported controller's nominal model and mixer: --vehicle, else the
  /// gains file's `validation.vehicle` (the tuner's nominal vehicle, whose
  /// Monte-Carlo samples are the scenarios' plants), else the one vehicle all
  /// scenarios share.
  VehicleParams controller_vehicle;
  std::string vehicle_source;
};

/// The scenarios of a verification. `validation.scenarios` entries are
/// built-in names or paths, `{scenario: NAME_OR_PATH}`, or inline scenario
/// maps `{name: N, scenario: {...}}` as the tuner writes them (read with
/// io::ParseScenario; errors name the gains file, the line and
/// `validation.scenarios[i].scenario.<field>`). Without the key: the defaults.
/// Throws io::InputError, also when the scenarios differ in loop timing or (with
/// no declared vehicle) in vehicle: one export serves one controller.
ValidationSet ValidationScenarios(const ControllerGains& gains, const YAML::Node& validation,
                                  const std::string& gains_file, const std::optional<VehicleParams>& vehicle_override);

/// Runs the verification. `validation` is the gains file's `validation:` node
/// (null when absent). Throws io::InputError for a malformed validation section.
VerificationReport VerifyGains(const ControllerGains& gains, const YAML::Node& validation,
                               const std::string& gains_file, const std::optional<VehicleParams>& vehicle_override,
                               const SilTolerance& tol = {});

}  // namespace quadsmc::firmware
