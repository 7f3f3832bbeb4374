// The gains file: the schema that `tune` writes and `simulate --gains` and
// `export --gains` read (docs/formats.md).
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "quadsmc/core/scenario.h"

namespace quadsmc::io {

inline constexpr const char* kGainsSchema = "quadsmc.gains/1";

struct GainsFile {
  ControllerGains gains{SmcGains{}};
  YAML::Node provenance;  ///< as written by `tune` (null when absent)
  YAML::Node validation;  ///< the tuner's held-out verdict (null when absent)
  YAML::Node cost;        ///< cost breakdown (null when absent)
};

/// Reads a gains file or a built-in name (data/gains/<name>.yaml: paper_smc, paper_pd, paper_pid, ...).
GainsFile ReadGainsFile(const std::string& path_or_name);
/// Parses gains from a YAML mapping (a file's root or an inline `gains:` map).
GainsFile ParseGains(const YAML::Node& node, const std::string& file, const std::string& path);

/// Controller name as in files: "smc", "pd" or "pid".
std::string ControllerName(const ControllerGains& g);

/// Emits the gains section (schema, controller, outer, inner) into an emitter map.
void EmitGains(YAML::Emitter& out, const ControllerGains& g);
/// A complete gains file without provenance.
std::string GainsToYaml(const ControllerGains& g);

}  // namespace quadsmc::io
