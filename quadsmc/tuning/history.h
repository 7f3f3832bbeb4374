// The history file: every evaluated point, written as it is evaluated, with
// numbers in C99 hex-float notation so that a resumed search reads back the
// exact doubles and NLopt retraces the interrupted path bit for bit.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "quadsmc/tuning/search.h"

namespace quadsmc::tuning {

inline constexpr const char* kHistoryHeader = "# quadsmc.tuning.history/1";

/// Appends entries to a history file (one line per point, flushed each time).
class HistoryWriter {
 public:
  /// Starts a new file, or appends when `append` and it exists.
  HistoryWriter(const std::string& path, std::uint64_t config_hash, bool append);
  ~HistoryWriter();
  HistoryWriter(const HistoryWriter&) = delete;
  HistoryWriter& operator=(const HistoryWriter&) = delete;
  void Append(const HistoryEntry& e);

 private:
  std::FILE* file_{nullptr};
};

/// Reads a history file. Throws std::runtime_error if it belongs to another
/// config (hash mismatch) or is malformed; a truncated last line is ignored.
EvaluationCache ReadHistory(const std::string& path, std::uint64_t config_hash);

/// FNV-1a 64-bit hash (of the config text).
std::uint64_t Fnv1a64(const std::string& bytes);
std::string HashHex(std::uint64_t h);

}  // namespace quadsmc::tuning
