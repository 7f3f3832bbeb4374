// What a calibration run found: the estimates with their sigmas, warnings
// and report. The file schema is owned by quadsmc/io/calibration_file.h;
// ToCalibrationFile maps a result onto it.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "quadsmc/io/calibration_file.h"

namespace quadsmc::calibration {

struct AnchorEstimate {
  int id{};
  Eigen::Vector3d p_WA{Eigen::Vector3d::Zero()};              ///< [m]
  Eigen::Vector3d position_sigma_m{Eigen::Vector3d::Zero()};  ///< [m] 1-sigma (0 when held fixed)
  /// measured range = true distance + range_bias_m [m]; nullopt when the run's
  /// range model has no bias for this anchor.
  std::optional<double> range_bias_m;
  double range_bias_sigma_m{};  ///< [m]
};

/// Range model terms shared by all anchors, when estimated.
struct RangeModelEstimate {
  std::optional<double> scale;  ///< s in rho = (1 + s) d + b
  double scale_sigma{};
  /// Total tag lever arm (log.yaml value + estimated correction) [m].
  std::optional<Eigen::Vector3d> tag_offset_B_m;
  Eigen::Vector3d tag_offset_sigma_m{Eigen::Vector3d::Zero()};
  /// Robust 1-sigma (1.4826 MAD) of the range residuals after calibration [m]:
  /// the range noise a filter flying this site should assume (`export` takes
  /// it for the UWB noise). nullopt when the run had no range residuals.
  std::optional<double> residual_sigma_m;
  /// The tag antenna's direction-dependent bias c . Y2(u_T) [m] (the
  /// anisotropy of the range model), when the run's model has it.
  std::optional<io::TagAnisotropy> tag_anisotropy_B_m;
  io::TagAnisotropy tag_anisotropy_sigma_m{io::TagAnisotropy::Zero()};
};

struct ImuEstimate {
  std::optional<Eigen::Vector3d> gyro_bias_B_radps;  ///< [rad/s]
  Eigen::Vector3d gyro_bias_sigma_radps{Eigen::Vector3d::Zero()};
  std::optional<Eigen::Vector3d> accel_bias_B_mps2;  ///< [m/s^2]
  Eigen::Vector3d accel_bias_sigma_mps2{Eigen::Vector3d::Zero()};
  /// calibrated = matrix * (measured - bias); nullopt = identity assumed.
  std::optional<Eigen::Matrix3d> accel_matrix;
  std::optional<Eigen::Matrix3d> gyro_matrix;
};

struct CalibrationResult {
  std::string method;                   ///< "survey", "imu-static", "flight"
  std::vector<AnchorEstimate> anchors;  ///< empty when anchors were not estimated
  RangeModelEstimate range_model;
  std::optional<ImuEstimate> imu;
  std::vector<std::string> warnings;  ///< observability and data warnings (also in the report)
  std::string report_markdown;        ///< human-readable report
};

/// The file's view of a result: sections and values not estimated are absent.
io::CalibrationFile ToCalibrationFile(const CalibrationResult& result);

/// io::CalibrationYaml(ToCalibrationFile(result)).
std::string CalibrationYaml(const CalibrationResult& result);

// Files are written by the one atomic writer, io::WriteFilesAtomic (quadsmc/io/atomic_file.h).

}  // namespace quadsmc::calibration
