// The sections of quadsmc_config.h that come from the controller and from a
// calibration file, each rendered into a ConfigWriter by one function.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "quadsmc/core/scenario.h"
#include "quadsmc/firmware/c/quadsmc_control.h"
#include "quadsmc/firmware/config_writer.h"
#include "quadsmc/io/calibration_file.h"

namespace quadsmc::firmware {

/// `quadsmc_config_controller`: controller kind, the gains of that kind (SMC
/// or geometric PD/PID), the vehicle, the loop timing. `params` is the C
/// struct built from the same gains (MakeControllerParams): the values the C
/// code reads are written from it where it rounds or derives them.
void WriteControllerSection(const ControllerGains& gains, const quadsmc_controller_params& params,
                            const VehicleParams& vehicle, const LoopRates& rates, const CascadeSettings& cascade,
                            ConfigWriter* w);

/// The anchors, range model and IMU calibration, with a
/// `QUADSMC_CONFIG_HAS_<PART> 1` or `0` macro for each part (and each optional
/// value) so that firmware can tell a value from its absence. Returns the
/// dotted names of the absent parts, in the order written.
std::vector<std::string> WriteCalibrationSection(const std::optional<io::CalibrationFile>& calibration,
                                                 ConfigWriter* w);

}  // namespace quadsmc::firmware
