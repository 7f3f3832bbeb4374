// What `quadsmc export` checks before it writes anything: the C controller
// flies the gains file's validation scenarios in software-in-the-loop, tracks
// the C++ cascade within a float32-derived tolerance, and meets the verdict.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/scenario.h"
#include "firmware/trajectory_compare.h"

namespace quadsmc::firmware {

/// Verdict limits on the C controller's run of each scenario (docs/export.md).
/// Overridable by the gains file's `validation.limits`.
struct VerdictLimits {
  double max_position_rms_last_half_m{0.10};  ///< |(rms_x, rms_y, rms_z)| over t >= T/2
  double max_attitude_rms_last_half{0.10};    ///< RMS of |e_R| over t >= T/2 (catches limit cycles)
  double max_tilt_rad{60.0 * M_PI / 180.0};
};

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
  std::vector<std::string> scenario_sources;  ///< where the list came from
  std::string tuner_verdict;                  ///< validation.verdict, "" when absent
  std::vector<std::string> problems;          ///< file-level problems (the tuner's verdict)
  std::vector<ScenarioVerdict> scenarios;
  VerdictLimits limits;
  bool passed() const;
  /// One line: "passed on helix, circle" or the first problems, ';'-separated.
  std::string Summary() const;
};

/// The scenarios of a verification, with the exported gains (and vehicle) in place.
std::vector<Scenario> ValidationScenarios(const SmcGains& gains, const YAML::Node& validation,
                                          const std::string& gains_file,
                                          const std::optional<VehicleParams>& vehicle_override,
                                          std::vector<std::string>* names);

/// Runs the verification. `validation` is the gains file's `validation:` node
/// (null when absent). Throws io::InputError for a malformed validation section.
VerificationReport VerifyGains(const SmcGains& gains, const YAML::Node& validation, const std::string& gains_file,
                               const std::optional<VehicleParams>& vehicle_override, const SilTolerance& tol = {});

}  // namespace quadsmc::firmware
