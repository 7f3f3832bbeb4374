// Whole-file helpers for tests that compare what a command wrote.
#pragma once

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace quadsmc::test {

/// The bytes of the file at `path` (empty when it cannot be opened).
inline std::string FileBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

/// Every regular file under `dir`, by its path relative to `dir`.
inline std::set<std::string> FilesUnder(const std::filesystem::path& dir) {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) names.insert(std::filesystem::relative(e.path(), dir).string());
  }
  return names;
}

}  // namespace quadsmc::test
