// Simulated flights for vehicle identification (docs/calibration.md, "Vehicle
// identification"): the closed loop flies an excitation manoeuvre and the log
// carries what a real vehicle would record: IMU (with the noise and turn-on
// biases of the scenario's sensor models), motion-capture pose (with its own
// noise) and the motor thrust commands the controller sent.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "quadsmc/core/estimation/estimated_state_controller.h"
#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/scenario.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/core/trajectory.h"
#include "quadsmc/io/flight_log.h"
#include "quadsmc/io/sim_flight_log.h"

namespace quadsmc::calibration {

/// Multi-sine excitation around (0, 0, 1.5) m, faded in over the first 3 s
/// from rest: x, y sums of sines (0.13-0.6 Hz, up to 1.2 m) for horizontal
/// speed (drag x, y) and tilt (roll and pitch moments: inertia xx, yy); z
/// sines (0.2, 0.45 Hz, 0.5 m) for thrust changes (thrust gain against the
/// accelerometer bias) and vertical speed (drag z); yaw swept back and forth
/// (up to ~1.5 rad/s) for the yaw moment and, combined with the tilting, the
/// gyroscopic coupling that separates inertia zz from k_Q. `hover_only`:
/// the same duration holding (0, 0, 1.5) m and yaw 0.
Trajectory ExcitationTrajectory(double duration_s, bool hover_only = false);

struct ExcitationLogOptions {
  double duration_s{60.0};
  bool hover_only{false};
  std::uint64_t seed{1};         ///< sensor and pose-noise streams
  double pose_noise_m{0.0005};   ///< [m] motion-capture position noise, 1-sigma per axis
  double pose_noise_rad{0.002};  ///< [rad] attitude noise, 1-sigma per axis
  /// Centre of mass offset from the motors' geometric centre in B [m] (x, y):
  /// the log's motor thrusts are those a vehicle with this offset needs to fly
  /// the simulated motion (the simulator's plant has its mass at the centre).
  Vec3d com_offset_B_m{Vec3d::Zero()};
};

/// The scenario flown: `vehicle` on the SMC cascade with the outer gains of
/// `experiment_smc` and inner beta = 20, lambda = 10 1/s (flies motor lags up to
/// ~40 ms), at
/// 1 kHz inner / 100 Hz outer, with the paper's IMU model (1 kHz, MPU6000
/// noise and turn-on biases); the controller reads the true state so that
/// the log is about the vehicle, not the estimator.
Scenario ExcitationScenario(const VehicleParams& vehicle, const ExcitationLogOptions& options);

struct ExcitationFlight {
  Scenario scenario;
  io::FlightLog log;  ///< imu, truth (100 Hz pose), motors (1 kHz), uwb and anchors, log.yaml
  bool diverged{false};
  SimulationResult result;  ///< metrics, and the log of every control step
  SensorRecord record;      ///< the sensor samples the log was made from
};

/// Flies `scenario` (normally ExcitationScenario's, maybe with other gains) on
/// the true state, recording its sensors, and builds the log: motion-capture
/// noise and the centre-of-mass offset from `options`.
ExcitationFlight FlyExcitationScenario(const Scenario& scenario, const ExcitationLogOptions& options);

/// The motion-capture noise of the excitation log (`options`' pose noise, a
/// stream of its own seeded from options.seed), one pose at a time in time
/// order: the poses FlyExcitationScenario writes to truth.csv.
class MotionCaptureNoise {
 public:
  explicit MotionCaptureNoise(const ExcitationLogOptions& options);
  /// `pose` with the next draw of position and attitude noise.
  TruthRow Apply(const TruthRow& pose);

 private:
  double sigma_m_, sigma_rad_;
  estimation::Rng rng_;
};

/// FlyExcitationScenario without holding the flight: the log rows (every
/// control step) and sensor samples go to `writer` as the run makes them,
/// truth with MotionCaptureNoise. Make `writer` with the options' centre of
/// mass offset and the vehicle's mixer, and call
/// writer.Finish(scenario.estimation, scenario.vehicle, scenario.name,
/// ExcitationLogNotes(scenario)) after; the files are those of
/// FlyExcitationScenario's log, byte for byte. Returns the result (metrics,
/// no log rows).
SimulationResult StreamExcitationFlight(const Scenario& scenario, const ExcitationLogOptions& options,
                                        io::SimulationLogWriter& writer);

/// The notes the excitation log adds to log.yaml (the vehicle's name).
std::map<std::string, std::string> ExcitationLogNotes(const Scenario& scenario);

/// Flies ExcitationScenario(vehicle, options) and builds the log.
ExcitationFlight SimulateExcitationFlight(const VehicleParams& vehicle, const ExcitationLogOptions& options = {});

}  // namespace quadsmc::calibration
