// One YAML file that sets any option of any calibration method
// (`quadsmc calibrate --options FILE.yaml`); see docs/calibration.md,
// "Options file".
#pragma once

#include <string>

#include "apps/calibrate_run.h"

namespace quadsmc::apps {

/// Overwrites the options that `path` names, leaves the others as they are.
/// Sections: `survey`, `imu_static`, `flight` (keys = the field names of
/// SurveyOptions, ImuStaticOptions, FlightOptions) and a top-level `method`.
/// Strict: unknown keys, wrong types and out-of-range values are refused.
/// @throws io::InputError (file:line: field 'name': reason)
void ApplyOptionsFile(const std::string& path, CalibrateOptions& options);

}  // namespace quadsmc::apps
