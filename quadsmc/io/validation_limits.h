// The verdict limits on a held-out or export-validation run: the tuner's
// config sets them (validation.limits), the tuner writes them into gains.yaml
// and checks its held-out runs against them, and `quadsmc export` checks the C
// controller's runs against the same values (docs/export.md, docs/tuning.md).
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "quadsmc/core/metrics.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::io {

struct ValidationLimits {
  double max_position_rms_last_half_m{0.10};  ///< |(rms_x, rms_y, rms_z)| over t >= T/2 [m]
  double max_attitude_rms_last_half{0.10};    ///< RMS of |e_R| over t >= T/2 (catches limit cycles) [-]
  double max_tilt_rad{60.0 * M_PI / 180.0};   ///< [rad]; `max_tilt_deg` in files
};

/// Reads a `limits:` mapping ({max_position_rms_last_half_m, max_attitude_rms_last_half,
/// max_tilt_deg}); missing keys keep `defaults`; unknown keys are errors.
ValidationLimits ParseValidationLimits(YamlMap& m, const ValidationLimits& defaults = {});

/// Emits the limits as a mapping (every key, tilt in degrees).
void EmitValidationLimits(YAML::Emitter& out, const ValidationLimits& limits);

/// Late-half position RMS norm over x, y, z [m].
double PositionRmsLastHalf(const RunMetrics& m);

/// The limits a completed run breaks, as sentences ("late position RMS 0.2 m
/// exceeds 0.1 m"); empty when all hold. Divergence is the caller's to report.
std::vector<std::string> LimitProblems(const RunMetrics& m, const ValidationLimits& limits);

}  // namespace quadsmc::io
