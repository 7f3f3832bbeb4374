// A simulated flight as a flight-log folder (docs/calibration.md, the flight-log folder): the
// sensor samples of a SensorRecord, the anchors as a tape-measured prior, and
// the truth the calibration can be checked against.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/core/estimation/estimated_state_controller.h"
#include "quadsmc/core/estimation/estimation_spec.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/core/vehicle.h"
#include "quadsmc/io/atomic_file.h"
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

/// Writes a simulation's log.csv and, if asked, its flight-log folder while
/// the run makes them: a LogSink for SimulationOptions::log_sink and a
/// SensorSink for SensorRecord::sink. Memory stays bounded by the files'
/// buffers (StreamedFile) whatever the duration, and the bytes are those of
/// LogToCsv, MakeFlightLog, AddMotorCommands and WriteFlightLog on the whole
/// run. Write into a StagedFolder: a run that fails leaves partial files.
class SimulationLogWriter final : public LogSink, public SensorSink {
 public:
  struct Options {
    std::string log_csv_path;  ///< log.csv
    /// log.csv keeps rows 0, n, 2n, ... of those the loop hands in (with a
    /// flight log, the loop logs every control step for motors.csv).
    long log_csv_every{1};
    /// The flight-log folder (created here); empty: no flight log, and the
    /// sensor calls are refused.
    std::string flight_log_dir;
    /// motors.csv re-mixed as AddMotorCommands does for a centre of mass at
    /// (x, y) of this offset [m] in B, with this vehicle's mixer (required
    /// when the offset is not zero); zero: each step's commands as applied.
    Eigen::Vector3d com_offset_B_m{Eigen::Vector3d::Zero()};
    std::optional<MotorMixer> mixer;
  };

  /// Creates log.csv (and the flight-log folder). @throws std::runtime_error.
  explicit SimulationLogWriter(const Options& options);

  void Add(const LogRow& row) override;
  void Imu(const estimation::ImuSample& sample) override;
  void Uwb(const estimation::UwbRange& range) override;
  void Truth(const TruthRow& row) override;

  /// Writes anchors.yaml and log.yaml of the flight log (if any) from the
  /// scenario's estimation spec and vehicle, and closes every file.
  /// motors.csv is removed (and log.yaml says why) if a thrust was negative.
  /// @throws std::runtime_error when a file cannot be written.
  /// `notes` are added to log.yaml's notes (as FlightLog::meta.notes).
  void Finish(const EstimationSpec& spec, const VehicleParams& vehicle, const std::string& scenario_name,
              const std::map<std::string, std::string>& notes = {});

  /// Rows handed in so far (every Add call).
  long rows() const { return rows_; }
  /// The most bytes the writer held in its buffers at any one time so far.
  std::size_t max_buffered_bytes() const { return max_buffered_bytes_; }

 private:
  StreamedFile& Open(std::optional<StreamedFile>& file, const char* name, const char* header);
  void NoteBuffered();

  const Options options_;
  StreamedFile log_csv_;
  std::optional<StreamedFile> imu_, uwb_, truth_, motors_;
  bool negative_thrust_{false};
  long rows_{0};
  std::size_t max_buffered_bytes_{0};
  std::string row_;  ///< one log.csv row (reused)
};

}  // namespace quadsmc::io
