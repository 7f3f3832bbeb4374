// Shared by the fuzz targets: the readers take file paths, so each input is
// written to a private temporary folder (one per process) and read back.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "quadsmc/io/input_error.h"

namespace quadsmc::fuzz {

/// A folder of this process, emptied at every call.
inline std::filesystem::path FreshFolder() {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("quadsmc_fuzz_" + std::to_string(::getpid()));
  // Removed when the run ends (libFuzzer exits normally after its -runs).
  struct RemoveAtExit {
    ~RemoveAtExit() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const RemoveAtExit remove_at_exit;
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes `bytes` as `name` in `dir`; returns the path.
inline std::string WriteInput(const std::filesystem::path& dir, const std::string& name, const std::string& bytes) {
  const std::filesystem::path p = dir / name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p.string();
}

inline std::string AsString(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// Runs a reader: returning or throwing io::InputError (bad input, reported
/// as one line) are the two allowed outcomes. Anything else that escapes
/// (another exception type) ends the process, which libFuzzer reports as a
/// crash: the contract is that every bad file is an InputError.
template <typename Reader>
void ExpectValueOrInputError(Reader&& read) {
  try {
    read();
  } catch (const io::InputError& e) {
    const std::string w = e.what();
    // The message is one line.
    if (w.find('\n') != std::string::npos) __builtin_trap();
  }
}

}  // namespace quadsmc::fuzz
