// `quadsmc calibrate`: UWB anchors, range biases and IMU biases from a flight log (docs/calibration.md).
#pragma once

#include "apps/command.h"

namespace quadsmc::apps {

/// Adds `calibrate` to the program's parser. Errors reach Main() as exceptions.
Command AddCalibrateCommand(CLI::App& app);

}  // namespace quadsmc::apps
