// A robustness sweep as plain data: base scenarios, the distributions of what
// varies between samples, and the pass limits (docs/sweep.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/core/scenario.h"
#include "quadsmc/io/validation_limits.h"

namespace quadsmc::sweep {

inline constexpr const char* kSweepSchema = "quadsmc.sweep/1";

/// One random quantity: uniform on [min, max] or normal(mean, sigma) truncated
/// at +-4 sigma, so that every draw has a known worst case the parser checks.
struct Distribution {
  enum class Kind { kUniform, kNormal };
  Kind kind{Kind::kUniform};
  double min{0.0}, max{0.0};     ///< kUniform
  double mean{0.0}, sigma{0.0};  ///< kNormal
  /// The smallest and largest value a draw can take.
  double Lowest() const { return kind == Kind::kUniform ? min : mean - 4.0 * sigma; }
  double Highest() const { return kind == Kind::kUniform ? max : mean + 4.0 * sigma; }
};

/// A varied vehicle parameter: `pct` deviations scale the nominal value by
/// (1 + x / 100); `abs` deviations add x (in the parameter's SI unit).
struct Deviation {
  Distribution dist;
  bool percent{true};
};

/// Which input a drawn column is; fixes how it is applied to the scenario.
enum class Quantity {
  kMass,         ///< true mass deviation from t = 0 (controller keeps its nominal model)
  kInertia,      ///< true inertia scale from t = 0 (percent only)
  kDrag,         ///< drag of vehicle and model (the controller's model includes drag)
  kMotorMax,     ///< per-motor thrust ceiling (vehicles with motor limits only)
  kPayloadTime,  ///< time of a payload mass step [s]
  kPayloadMass,  ///< mass of the payload step (pct of nominal or kg)
  kForceX,
  kForceY,
  kForceZ,  ///< constant force in W [N], whole run
  kTorqueX,
  kTorqueY,
  kTorqueZ,    ///< constant torque in B [N m], whole run
  kGustSigma,  ///< gust force sigma on every axis [N]
  kInitX,
  kInitY,
  kInitZ,              ///< initial position offset in W [m]
  kMotorTimeConstant,  ///< motor lag tau (pct of the vehicle's, or s)
  kComputationDelay,   ///< extra whole control periods of computation delay (rounded down, >= 0)
};

/// A column of drawn values: its quantity, distribution and the draw slot of
/// the counter-based generator (fixed by the quantity, not by file order).
struct VariedInput {
  Quantity quantity{Quantity::kMass};
  Deviation deviation;
  std::string column;  ///< samples.csv header, unit in the name ("mass_pct", "force_x_N")
  int slot{0};
};

struct SweepConfig {
  std::string source;  ///< file or "embedded:<name>", for messages and the report
  std::uint64_t seed{1};
  long samples{1000};
  /// Base scenarios as read (built-in names or files); sample i runs base i mod B.
  std::vector<Scenario> scenarios;
  std::vector<std::string> scenario_names;
  /// Gains for every run: from the config, `--gains`, or each scenario's own.
  std::optional<ControllerGains> gains;
  std::vector<VariedInput> inputs;
  /// Gust correlation time and whether each sample draws its own gust seed.
  double gust_correlation_time_s{0.5};
  bool random_gust_seed{false};
  /// Estimated-state scenarios: each sample draws its own sensor seed.
  bool random_sensor_seed{false};
  io::ValidationLimits limits;
};

/// Reads a sweep file or a built-in name (data/sweeps/<name>.yaml). Every
/// problem is an io::InputError naming file, line and field.
SweepConfig ReadSweepConfig(const std::string& path_or_name);
SweepConfig ParseSweepConfig(const YAML::Node& root, const std::string& file, const std::string& base_dir);

}  // namespace quadsmc::sweep
