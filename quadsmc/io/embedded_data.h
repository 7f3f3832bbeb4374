// Files of data/ compiled into the program, so `quadsmc` runs without the source tree.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace quadsmc::io {

/// Text of data/<kind>/<name>.yaml, e.g. EmbeddedFile("vehicles", "paper_table1").
std::optional<std::string> EmbeddedFile(const std::string& kind, const std::string& name);
/// Names available for a kind ("vehicles", "gains", "scenarios", "tuning", "paper").
std::vector<std::string> EmbeddedNames(const std::string& kind);

}  // namespace quadsmc::io
