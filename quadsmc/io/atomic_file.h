// Output files are written whole or not at all: a temporary file in the same
// folder, flushed, then renamed over the target.
#pragma once

#include <string>

namespace quadsmc::io {

/// Writes `contents` to `path` atomically; creates parent folders. Throws
/// std::runtime_error naming the path on failure (nothing is left behind).
void WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace quadsmc::io
