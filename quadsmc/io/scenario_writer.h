// Scenario -> YAML: the inverse of ParseScenario (quadsmc/io/scenario_io.h). What it
// writes reads back to an equal Scenario, so a simulation of the read-back
// scenario is bit-identical to one of the original (tests/io/scenario_writer_test.cc).
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "quadsmc/core/scenario.h"
#include "quadsmc/io/exact_number.h"

namespace quadsmc::io {

struct ScenarioWriteOptions {
  /// false: no `gains` key. The reader then gives the controller's default
  /// gains; for callers that substitute their own gains (the held-out
  /// scenarios in a gains file, which `export` flies with the file's gains).
  bool gains{true};
  /// false: leave out an `estimation` section that equals the defaults on a
  /// `state: true` scenario (the reader restores the same defaults).
  bool default_estimation{false};
};

/// Emits the scenario as one YAML mapping into `out` (which may be inside a
/// larger document). Every value the reader reads is written: the vehicle
/// inline with all its parameters, the trajectory of any kind (a CSV spline as
/// its knots, `type: spline`), the initial attitude as the exact matrix R_WB,
/// the divergence tilt in radians, seeds as 64-bit integers. Doubles are
/// written in their shortest form that reads back to the same double
/// (std::to_chars). Throws std::invalid_argument naming the field when a value
/// cannot be written (a non-finite number where the reader needs a finite one).
void EmitScenario(YAML::Emitter& out, const Scenario& s, const ScenarioWriteOptions& options = {});

/// A complete scenario document (EmitScenario plus a trailing newline).
std::string ScenarioToYaml(const Scenario& s, const ScenarioWriteOptions& options = {});

/// A vehicle mapping as ParseVehicle reads it (used by EmitScenario).
void EmitVehicle(YAML::Emitter& out, const VehicleParams& v);

}  // namespace quadsmc::io
