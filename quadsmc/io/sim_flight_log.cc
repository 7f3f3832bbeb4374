#include "quadsmc/io/sim_flight_log.h"

#include <filesystem>
#include <stdexcept>
#include <string>

#include "quadsmc/core/estimation/random.h"
#include "quadsmc/io/results_io.h"

namespace quadsmc::io {
namespace {

// A vehicle without motor limits may pull on a rotor; no real motor does, and
// the flight-log reader refuses it.
void NoteNegativeThrust(LogMetadata* meta) {
  meta->notes["motors"] =
      "motors.csv not written: the simulated vehicle applied negative motor thrusts "
      "(it has no motor limits)";
}

void SetMixer(const VehicleParams& vehicle, LogMetadata* meta) {
  meta->arm_length_m = vehicle.arm_length_m;
  meta->yaw_moment_per_thrust_m = vehicle.yaw_moment_per_thrust_m;
}

// The log.csv path, after creating the flight-log folder (if any) beside it.
std::string PrepareFolders(const SimulationLogWriter::Options& o) {
  if (!o.flight_log_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.flight_log_dir, ec);
    if (ec) throw std::runtime_error(o.flight_log_dir + ": cannot create folder: " + ec.message());
  }
  return o.log_csv_path;
}

}  // namespace

FlightLog MakeFlightLog(const SensorRecord& record, const EstimationSpec& spec, double gravity,
                        const std::string& scenario_name) {
  FlightLog log;
  log.imu.reserve(record.imu.size());
  for (const auto& s : record.imu) log.imu.push_back(ImuSample{s.t_s, s.gyro_B, s.accel_B});
  log.uwb.reserve(record.uwb.size());
  for (const auto& r : record.uwb) log.uwb.push_back(UwbRange{r.t_s, r.anchor_id, r.range_m, 0});
  // A stream of its own (the sensors use 4 seed + 0..2).
  estimation::Rng rng(4 * spec.seed + 3);
  const double s = spec.log_anchor_prior_sigma_m;
  for (const auto& a : spec.anchors) {
    const double dx = rng.Normal();
    const double dy = rng.Normal();
    const double dz = rng.Normal();
    log.anchors.push_back(AnchorPrior{a.id, a.p_WA + s * Eigen::Vector3d(dx, dy, dz), s});
  }
  std::vector<TruthPose> truth;
  truth.reserve(record.truth.size());
  for (const auto& x : record.truth) truth.push_back(TruthPose{x.t_s, x.p_WB, x.q_WB});
  log.truth = std::move(truth);
  log.meta.tag_offset_B_m = spec.uwb.tag_offset_B_m;
  log.meta.gravity_mps2 = gravity;
  log.meta.notes["source"] = "quadsmc simulate (scenario " + scenario_name + ")";
  log.meta.notes["seed"] = std::to_string(spec.seed);
  log.meta.notes["anchor_prior"] = "true anchors moved by N(0, " + std::to_string(s) + " m^2) per axis";
  return log;
}

namespace {

// The thrusts a vehicle whose centre of mass sits at (c_x, c_y) needs for the
// motion that `applied_N` gave the centred plant: M_x = l (T2 - T4) - c_y T and
// M_y = l (T3 - T1) + c_x T about the offset centre of mass, so the same motion
// needs l (T2 - T4) = M_x + c_y T and l (T3 - T1) = M_y - c_x T.
Vec4d RemixedThrusts(const MotorMixer& mixer, const Eigen::Vector3d& c, const Vec4d& applied_N) {
  if (c.x() == 0.0 && c.y() == 0.0) return applied_N;
  Vec4d u = mixer.ToInputs(applied_N);
  u[1] += c.y() * u[0];
  u[2] -= c.x() * u[0];
  return mixer.ToMotorThrusts(u);
}

}  // namespace

void AddMotorCommands(FlightLog& log, const std::vector<LogRow>& rows, const VehicleParams& vehicle,
                      const Eigen::Vector3d& c) {
  const MotorMixer mixer(vehicle.arm_length_m, vehicle.yaw_moment_per_thrust_m);
  std::vector<MotorCommand> motors;
  motors.reserve(rows.size());
  for (const LogRow& row : rows) motors.push_back({row.t_s, RemixedThrusts(mixer, c, row.motor_commands_N), 0});
  for (const auto& m : motors) {
    if ((m.thrust_N.array() < 0.0).any()) {
      NoteNegativeThrust(&log.meta);
      return;
    }
  }
  log.motors = std::move(motors);
  SetMixer(vehicle, &log.meta);
}

SimulationLogWriter::SimulationLogWriter(const Options& options)
    : options_(options), log_csv_(PrepareFolders(options)) {
  if ((options.com_offset_B_m.x() != 0.0 || options.com_offset_B_m.y() != 0.0) && !options.mixer) {
    throw std::logic_error("SimulationLogWriter: a centre-of-mass offset needs the vehicle's mixer");
  }
  log_csv_.Append(LogCsvHeader());
  NoteBuffered();
}

StreamedFile& SimulationLogWriter::Open(std::optional<StreamedFile>& file, const char* name, const char* header) {
  if (!file) {
    if (options_.flight_log_dir.empty())
      throw std::logic_error("SimulationLogWriter: sensor data without a flight log");
    file.emplace((std::filesystem::path(options_.flight_log_dir) / name).string());
    file->Append(header);
  }
  return *file;
}

void SimulationLogWriter::NoteBuffered() {
  std::size_t n = log_csv_.buffered_bytes();
  for (const auto* f : {&imu_, &uwb_, &truth_, &motors_}) n += *f ? (*f)->buffered_bytes() : 0;
  max_buffered_bytes_ = std::max(max_buffered_bytes_, n);
}

void SimulationLogWriter::Add(const LogRow& row) {
  if (rows_ % options_.log_csv_every == 0) {
    row_.clear();
    AppendLogCsvRow(row, &row_);
    log_csv_.Append(row_);
  }
  ++rows_;
  // motors.csv: each control step's ESC commands (as AddMotorCommands, with
  // the options' centre-of-mass offset); a rotor that pulls voids the whole file.
  if (!options_.flight_log_dir.empty() && !negative_thrust_) {
    const bool remix = options_.com_offset_B_m.x() != 0.0 || options_.com_offset_B_m.y() != 0.0;
    const Vec4d thrust_N =
        remix ? RemixedThrusts(*options_.mixer, options_.com_offset_B_m, row.motor_commands_N) : row.motor_commands_N;
    if ((thrust_N.array() < 0.0).any()) {
      negative_thrust_ = true;
    } else {
      Open(motors_, "motors.csv", kMotorsCsvHeader).Append(MotorsCsvRow(MotorCommand{row.t_s, thrust_N, 0}));
    }
  }
  NoteBuffered();
}

void SimulationLogWriter::Imu(const estimation::ImuSample& s) {
  Open(imu_, "imu.csv", kImuCsvHeader).Append(ImuCsvRow(ImuSample{s.t_s, s.gyro_B, s.accel_B}));
  NoteBuffered();
}

void SimulationLogWriter::Uwb(const estimation::UwbRange& r) {
  Open(uwb_, "uwb.csv", kUwbCsvHeader).Append(UwbCsvRow(UwbRange{r.t_s, r.anchor_id, r.range_m, 0}));
  NoteBuffered();
}

void SimulationLogWriter::Truth(const TruthRow& x) {
  Open(truth_, "truth.csv", kTruthCsvHeader).Append(TruthCsvRow(TruthPose{x.t_s, x.p_WB, x.q_WB}));
  NoteBuffered();
}

void SimulationLogWriter::Finish(const EstimationSpec& spec, const VehicleParams& vehicle,
                                 const std::string& scenario_name, const std::map<std::string, std::string>& notes) {
  log_csv_.Close();
  if (options_.flight_log_dir.empty()) return;
  for (auto* f : {&imu_, &uwb_, &truth_, &motors_}) {
    if (*f) (*f)->Close();
  }
  // The anchors and notes of MakeFlightLog, then the mixer or the note of AddMotorCommands.
  FlightLog head = MakeFlightLog(SensorRecord{}, spec, vehicle.gravity_mps2, scenario_name);
  if (negative_thrust_) {
    NoteNegativeThrust(&head.meta);
    if (motors_) {
      motors_.reset();
      std::filesystem::remove(std::filesystem::path(options_.flight_log_dir) / "motors.csv");
    }
  } else {
    SetMixer(vehicle, &head.meta);
  }
  for (const auto& [key, text] : notes) head.meta.notes[key] = text;
  const std::filesystem::path dir(options_.flight_log_dir);
  if (!head.anchors.empty()) {
    StreamedFile anchors((dir / "anchors.yaml").string());
    anchors.Append(AnchorsYamlText(head.anchors));
    anchors.Close();
  }
  StreamedFile meta((dir / "log.yaml").string());
  meta.Append(LogYamlText(head.meta));
  meta.Close();
}

}  // namespace quadsmc::io
