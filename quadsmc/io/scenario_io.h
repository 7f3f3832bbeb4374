// Vehicle and scenario files (docs/formats.md): strict parsing into core types.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "quadsmc/core/scenario.h"

namespace quadsmc::io {

/// The longest `duration_s` a scenario file may ask for [s]: one day.
inline constexpr double kMaxScenarioDurationS = 86400.0;

/// A vehicle file or a built-in name ("paper_table1", "quad_2kg_realistic").
VehicleParams ReadVehicle(const std::string& path_or_name);
VehicleParams ParseVehicle(const YAML::Node& node, const std::string& file, const std::string& path);

/// A scenario file or a built-in name (data/scenarios/<name>.yaml). Relative
/// paths inside it are resolved against its folder. The result is validated
/// (ValidateScenario); problems are reported with file, line and field.
Scenario ReadScenario(const std::string& path_or_name);
/// @param path dotted field path of `node` inside `file` ("" for a scenario
///   file's root; e.g. "validation.scenarios[3].scenario" for an inline map), so
///   that errors name the full field.
Scenario ParseScenario(const YAML::Node& node, const std::string& file, const std::string& base_dir,
                       const std::string& path = "");

/// A trajectory mapping ({type: helix, ...}); used by scenarios and tuning configs.
Trajectory ParseTrajectory(const YAML::Node& node, const std::string& file, const std::string& path,
                           const std::string& base_dir);
/// A scenario's `estimation:` mapping (sensors and estimators), checked with
/// ValidateEstimation; `path` is its dotted field path ("estimation").
EstimationSpec ParseEstimationSection(const YAML::Node& node, const std::string& file, const std::string& path);
/// A list of disturbance entries.
DisturbanceSpec ParseDisturbances(const YAML::Node& seq, const std::string& file, const std::string& path);

/// Reads a `t,x,y,z,yaw` CSV into a spline trajectory.
Trajectory ReadTrajectoryCsv(const std::string& path);

}  // namespace quadsmc::io
