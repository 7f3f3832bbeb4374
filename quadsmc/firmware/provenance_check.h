// Export's check of the tuning provenance: the calibration (and vehicle) that
// export is given against those the gains file says the gains were tuned with.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "quadsmc/io/gains_io.h"

namespace quadsmc::firmware {

/// A file export was given, by hash ("" path: not given).
struct GivenInput {
  std::string path;
  std::string sha256;
};

struct ProvenanceCheck {
  /// The header's "tuned with" line: the files and hashes gains.yaml names, or why there are none.
  std::string tuned_with;
  /// One sentence per mismatch; empty when everything given matches the tuning.
  std::vector<std::string> warnings;
};

/// Compares `calibration` and `vehicle` with `provenance.calibration` and
/// `provenance.vehicle` of a gains file written by `quadsmc tune`. Gains
/// without provenance (the built-in paper gains) were not tuned here: nothing
/// to compare, no warning. A mismatch is a warning, not an error: a user may
/// export on a newer calibration on purpose, and the header records it.
ProvenanceCheck CheckTuningProvenance(const io::GainsFile& gains, const GivenInput& calibration,
                                      const GivenInput& vehicle);

}  // namespace quadsmc::firmware
