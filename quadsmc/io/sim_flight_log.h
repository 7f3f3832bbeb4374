// A simulated flight as a flight-log folder (INTERFACES.md section 1): the
// sensor samples of a SensorRecord, the anchors as a tape-measured prior, and
// the truth the calibration can be checked against.
#pragma once

#include "quadsmc/core/estimation/estimated_state_controller.h"
#include "quadsmc/core/estimation/estimation_spec.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::io {

/// anchors.yaml holds each true anchor moved by a seeded N(0, s^2) offset per
/// axis, s = spec.log_anchor_prior_sigma_m, written with sigma s (stream seeded
/// from spec.seed, independent of the sensor streams). log.yaml carries the
/// tag lever arm, gravity and notes (scenario name, seed, prior sigma).
FlightLog MakeFlightLog(const SensorRecord& record, const EstimationSpec& spec, double gravity,
                        const std::string& scenario_name);

}  // namespace quadsmc::io
