// The calibration-result file: what `quadsmc calibrate` writes and `quadsmc
// export` reads (docs/calibration.md, "Output"). One struct, its writer and
// its strict reader; sections and sigmas a run did not estimate stay absent.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace quadsmc::io {

struct CalibratedAnchor {
  int id{0};
  Eigen::Vector3d p_WA_m{Eigen::Vector3d::Zero()};  ///< position in W [m]
  std::optional<double> range_bias_m;               ///< measured = true + bias [m]
  std::optional<double> range_bias_sigma_m;         ///< 1-sigma [m]
  std::optional<Eigen::Vector3d> position_sigma_m;  ///< 1-sigma per axis [m]
};

struct CalibratedImu {
  std::optional<Eigen::Vector3d> gyro_bias_B_radps;
  std::optional<Eigen::Vector3d> gyro_bias_sigma_radps;
  std::optional<Eigen::Vector3d> accel_bias_B_mps2;
  std::optional<Eigen::Vector3d> accel_bias_sigma_mps2;
  std::optional<Eigen::Matrix3d> accel_matrix;  ///< calibrated = matrix (measured - bias)
  std::optional<Eigen::Matrix3d> gyro_matrix;
};

/// Coefficients of the tag antenna's direction-dependent range bias [m]:
/// bias(u_T) = c . Y2(u_T), Y2 the five real spherical harmonics of degree 2
/// at the unit vector u_T from the tag to the anchor in the body frame B,
/// each scaled to a mean square of 1 over the sphere (docs/calibration.md,
/// "Output"; quadsmc/core/estimation/antenna_anisotropy.h evaluates it).
using TagAnisotropy = Eigen::Matrix<double, 5, 1>;

struct CalibratedRangeModel {
  std::optional<double> scale;  ///< rho = (1 + scale) |p_WA - p_WT| + bias [-]
  std::optional<double> scale_sigma;
  std::optional<Eigen::Vector3d> tag_offset_B_m;
  std::optional<Eigen::Vector3d> tag_offset_sigma_m;
  std::optional<double> residual_sigma_m;  ///< robust range-residual 1-sigma after calibration [m]
  /// measured range = model + c . Y2(u_T) (present when the chosen model has the anisotropy) [m]
  std::optional<TagAnisotropy> tag_anisotropy_B_m;
  std::optional<TagAnisotropy> tag_anisotropy_sigma_m;  ///< 1-sigma of each coefficient [m]
};

struct CalibrationFile {
  std::string method;                     ///< as written by calibrate ("" when absent)
  std::vector<CalibratedAnchor> anchors;  ///< empty: section absent
  std::optional<CalibratedRangeModel> range_model;
  std::optional<CalibratedImu> imu;
};

/// Reads and checks a calibration YAML; throws io::InputError (file:line: field: reason).
/// Anchor ids must be unique and >= 0; sigmas >= 0; matrices invertible.
CalibrationFile ReadCalibrationFile(const std::string& path);

/// The YAML text of `file`: every present value, shortest round-trip decimal
/// form (reading it back gives the same doubles); absent values left out.
std::string CalibrationYaml(const CalibrationFile& file);

}  // namespace quadsmc::io
