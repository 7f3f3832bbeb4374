// SHA-256 of input files: how gains, calibration and vehicle files are named
// in provenance (gains.yaml) and in the exported firmware header.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace quadsmc::io {

/// SHA-256 (FIPS 180-4) as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

/// The bytes a file argument refers to: the regular file `path_or_name`, else
/// the built-in data/<kind>/<name>.yaml (kind "vehicles", "gains", ...);
/// nullopt when neither exists.
std::optional<std::string> InputFileBytes(const std::string& kind, const std::string& path_or_name);

}  // namespace quadsmc::io
