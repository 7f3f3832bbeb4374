// A simulated flight as a flight-log folder (docs/calibration.md, the flight-log folder): the
// sensor samples of a SensorRecord, the anchors as a tape-measured prior, and
// the truth the calibration can be checked against.
#pragma once

#include "quadsmc/core/estimation/estimated_state_controller.h"
#include "quadsmc/core/estimation/estimation_spec.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/core/vehicle.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::io {

/// anchors.yaml holds each true anchor moved by a seeded N(0, s^2) offset per
/// axis, s = spec.log_anchor_prior_sigma_m, written with sigma s (stream seeded
/// from spec.seed, independent of the sensor streams). log.yaml carries the
/// tag lever arm, gravity and notes (scenario name, seed, prior sigma).
FlightLog MakeFlightLog(const SensorRecord& record, const EstimationSpec& spec, double gravity,
                        const std::string& scenario_name);

/// Adds motors.csv from a simulation log recorded at every control step
/// (SimulationOptions::log_rate_hz = the inner rate): each row's motor
/// commands (LogRow::motor_commands_N, what the ESCs were asked for; the
/// motors' own lag is the vehicle's, not the log's), held until the next row,
/// and the mixer geometry to log.yaml.
/// `com_offset_B_m` (x, y) re-mixes the thrusts into those a vehicle whose
/// centre of mass sits there needs for the same motion (0: as applied).
/// When a thrust is negative (a vehicle without motor limits), no motors are
/// added and log.yaml's notes say why.
void AddMotorCommands(FlightLog& log, const std::vector<LogRow>& rows, const VehicleParams& vehicle,
                      const Eigen::Vector3d& com_offset_B_m = Eigen::Vector3d::Zero());

}  // namespace quadsmc::io
