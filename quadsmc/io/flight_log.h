// The flight-log folder of docs/calibration.md: reader (strict, every
// error names file, line and field) and writer (shortest round-trip decimal,
// so a log written and read back holds bit-identical numbers).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadsmc/io/input_error.h"

namespace quadsmc::io {

/// One row of imu.csv. Both vectors are in the body frame B.
struct ImuSample {
  double t_s{};                                    ///< sample time [s]
  Eigen::Vector3d w_m_B{Eigen::Vector3d::Zero()};  ///< measured angular rate [rad/s]
  Eigen::Vector3d a_m_B{Eigen::Vector3d::Zero()};  ///< measured specific force [m/s^2]
};

/// One row of uwb.csv: measured tag-to-anchor distance.
struct UwbRange {
  double t_s{};      ///< [s]
  int anchor{};      ///< anchor id (present in anchors.yaml)
  double range_m{};  ///< [m]
  int line{};        ///< 1-based line in uwb.csv (0 for ranges built in memory)
};

/// One anchor of anchors.yaml: prior (tape-measured) position and its 1-sigma.
struct AnchorPrior {
  int id{};
  Eigen::Vector3d p_WA{Eigen::Vector3d::Zero()};  ///< [m]
  double sigma_m{};                               ///< [m] per axis; 0 means "known exactly" (held fixed by calibration)
};

/// One row of truth.csv: pose of B in W.
struct TruthPose {
  double t_s{};                                             ///< [s]
  Eigen::Vector3d p_WB{Eigen::Vector3d::Zero()};            ///< [m]
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};  ///< body-to-world, unit
};

/// One row of anchor_ranges.csv.
struct AnchorRange {
  double t_s{};      ///< [s]
  int a{};           ///< anchor id
  int b{};           ///< anchor id
  double range_m{};  ///< [m]
};

/// One row of motors.csv: the per-motor thrust commands, held from t until the
/// next row (zero-order hold), motor numbering and layout as in the vehicle's
/// mixing (T1 at +x, T2 at +y, T3 at -x, T4 at -y; T1, T3 spin so that
/// Q_i = +k_Q T_i, T2, T4 the other way). A file with u1..u4 columns is
/// converted to T1..T4 with the mixer of log.yaml on reading.
struct MotorCommand {
  double t_s{};                                       ///< [s]
  Eigen::Vector4d thrust_N{Eigen::Vector4d::Zero()};  ///< T1..T4 [N]
  int line{};                                         ///< 1-based line in motors.csv (0 in memory)
};

/// log.yaml.
struct LogMetadata {
  Eigen::Vector3d tag_offset_B_m{Eigen::Vector3d::Zero()};  ///< UWB tag position in B [m]
  double gravity_mps2{9.81};                                ///< local gravity [m/s^2]
  /// Mixer geometry the motor commands refer to (required with motors.csv):
  /// centre-to-motor-axis distance l [m] and yaw moment per thrust k_Q [m].
  std::optional<double> arm_length_m;
  std::optional<double> yaw_moment_per_thrust_m;
  /// Other top-level keys (free-form notes), scalar values kept as text.
  std::map<std::string, std::string> notes;
};

/// Everything a flight-log folder holds. Empty vectors mean "file absent".
struct FlightLog {
  std::vector<ImuSample> imu;
  std::vector<UwbRange> uwb;
  std::vector<AnchorPrior> anchors;
  std::optional<std::vector<TruthPose>> truth;
  std::optional<std::vector<AnchorRange>> anchor_ranges;
  std::optional<std::vector<MotorCommand>> motors;  ///< motors.csv (always as T1..T4)
  LogMetadata meta;
  std::string folder;  ///< where it was read from ("" when built in memory)

  /// Index into `anchors` of the anchor with this id, or -1.
  int AnchorIndex(int id) const;
};

/// Reads a flight-log folder. Every file is optional except that the folder
/// must hold imu.csv or uwb.csv, and uwb.csv needs anchors.yaml (ids are
/// checked against it).
/// @throws InputError naming file, line and field on the first problem:
///   missing file/column, empty file, non-numeric cell (stray text line),
///   NaN/inf, time going backwards, negative range, ranges whose median is
///   above kMaxPlausibleMedianRange_m (millimetres), unknown anchor id,
///   non-unit quaternion, duplicate anchor id; in motors.csv: neither or both
///   of the column sets T1..T4 and u1..u4, a negative thrust, a median motor
///   command above kMaxPlausibleMotorThrust_N (PWM microseconds or grams), and
///   no arm_length_m / yaw_moment_per_thrust_m in log.yaml.
FlightLog ReadFlightLog(const std::string& folder);

/// Which row files of a flight-log folder ReadFlightLog keeps in memory. A
/// file present but not kept is still read and checked row by row, with the
/// same errors (a broken file is bad input whatever the method), but none of
/// its rows is held: a calibration that needs only some files reads a long log
/// in the memory of those files. anchors.yaml and log.yaml are always kept.
struct FlightLogParts {
  bool imu{true};
  bool uwb{true};
  bool truth{true};
  bool anchor_ranges{true};
  bool motors{true};
};

/// ReadFlightLog keeping only `keep`; the parts not kept are left empty.
FlightLog ReadFlightLog(const std::string& folder, const FlightLogParts& keep);

/// Reads an anchors.yaml-style file (also used for anchors_surveyed.yaml).
std::vector<AnchorPrior> ReadAnchorsYaml(const std::string& path);

/// Writes the folder (created if needed). Files for empty parts are not
/// written; log.yaml is always written. Numbers use the shortest decimal that
/// reads back to the same double.
/// @throws std::runtime_error when a file cannot be written.
void WriteFlightLog(const FlightLog& log, const std::string& folder);

/// The text WriteFlightLog writes, one piece at a time, for writers that
/// stream a long log instead of holding it (same bytes). Each row ends in '\n'.
/// @{
inline constexpr const char* kImuCsvHeader = "t,gx,gy,gz,ax,ay,az\n";
inline constexpr const char* kUwbCsvHeader = "t,anchor,range\n";
inline constexpr const char* kTruthCsvHeader = "t,x,y,z,qw,qx,qy,qz\n";
inline constexpr const char* kMotorsCsvHeader = "t,T1,T2,T3,T4\n";
std::string ImuCsvRow(const ImuSample& s);
std::string UwbCsvRow(const UwbRange& u);
std::string TruthCsvRow(const TruthPose& x);
std::string MotorsCsvRow(const MotorCommand& c);
std::string AnchorsYamlText(const std::vector<AnchorPrior>& anchors);
std::string LogYamlText(const LogMetadata& meta);
/// @}

/// A median UWB range above this [m] means the file is not in metres
/// (indoor/outdoor UWB two-way ranging tops out well below 100 m).
inline constexpr double kMaxPlausibleMedianRange_m = 100.0;
/// A median per-motor command above this [N] means the file is not in newtons
/// (PWM pulse widths are 1000-2000 us; a 200 N rotor lifts a 80 kg vehicle).
inline constexpr double kMaxPlausibleMotorThrust_N = 200.0;
/// |q| must be within this of 1 (files carry >= 6 significant digits).
inline constexpr double kQuaternionNormTol = 1e-3;

}  // namespace quadsmc::io
