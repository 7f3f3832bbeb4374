// Seeded synthetic flight logs with known defects, for the tests and the
// benchmarks (so that neither needs the real data). A fixture, not part of the
// installed libraries; it keeps the namespace of the calibration it exercises.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

struct SyntheticSurveyOptions {
  std::uint32_t seed{1};
  double duration{120.0};      ///< [s]
  /// Tag trajectory: 0 slow Lissajous with turning yaw, 1 faster figure-eight
  /// with yaw swinging, 2 orbit at two heights with larger tilts.
  int trajectory{0};
  double uwb_rate_hz{100.0};   ///< ranges per second, all anchors (round robin)
  double truth_rate_hz{100.0};
  double imu_rate_hz{200.0};   ///< 0: no imu.csv
  int n_anchors{8};            ///< on the corners of a box (up to 8), then on its edges
  Eigen::Vector3d anchor_box_min{-3.0, -3.0, 0.3};  ///< [m]
  Eigen::Vector3d anchor_box_max{3.0, 3.0, 2.7};    ///< [m]
  bool coplanar_anchors{false};  ///< put every anchor at the box's upper height
  bool collinear_anchors{false}; ///< put every anchor on the box's x axis edge
  double range_sigma_m{0.05};    ///< [m] Gaussian range noise
  /// [m] per anchor a, range_sigma_per_anchor_m[a % size] replaces range_sigma_m (empty: not used)
  std::vector<double> range_sigma_per_anchor_m{};
  double bias_sigma{0.1};        ///< [m] per-anchor true biases ~ N(0, bias_sigma^2)
  double range_scale{0.0};       ///< true s in rho = (1 + s) d + b
  /// [m] true tag antenna anisotropy: every coefficient of Degree2Harmonics
  /// ~ N(0, sigma^2) (range model of AnisotropicRangeResidual); 0: none (and
  /// no draws, so the other values of a seed are unchanged).
  double anisotropy_sigma{0.0};
  /// [m] the same for a degree-2 field of each anchor.
  double anchor_anisotropy_sigma{0.0};
  double nlos_probability{0.03}; ///< share of ranges with a positive NLOS excess
  double nlos_mean{0.6};         ///< [m] mean of the exponential NLOS excess
  double prior_error{0.2};       ///< [m] prior = true + U(-e, e) per axis
  double prior_sigma{0.3};       ///< [m] sigma written to anchors.yaml
  Eigen::Vector3d tag_offset_B{0.0, 0.0, 0.05};  ///< [m] true lever arm (also written to log.yaml)
  Eigen::Vector3d tag_offset_error_B{Eigen::Vector3d::Zero()};  ///< [m] true - logged lever arm
  double truth_gap_period{10.0};  ///< [s] one truth dropout every period (0: none)
  double truth_gap_length{0.2};   ///< [s]
  Eigen::Vector3d gyro_bias_radps{0.01, -0.02, 0.005};  ///< in B
  Eigen::Vector3d accel_bias_mps2{0.1, -0.05, 0.2};     ///< in B
  double gyro_noise_radps{0.002};                       ///< per sample
  double accel_noise_mps2{0.02};                        ///< per sample
  double gravity_mps2{9.81};
};

/// The values a calibration should recover.
struct SyntheticSurveyTruth {
  std::vector<Eigen::Vector3d> p_WA;  ///< per anchor, same order as log.anchors
  std::vector<double> bias;           ///< [m]
  double range_scale{};
  std::vector<Eigen::Matrix<double, 5, 1>> anisotropy_anchor;  ///< [m] degree-2 coefficients (empty: none)
  Eigen::Matrix<double, 5, 1> anisotropy_tag{Eigen::Matrix<double, 5, 1>::Zero()};  ///< [m] degree 2
  Eigen::Vector3d tag_offset_B{Eigen::Vector3d::Zero()};
  int n_nlos{};
};

struct SyntheticSurveyLog {
  io::FlightLog log;
  SyntheticSurveyTruth truth;
};

/// A handheld-like tag trajectory (by default a Lissajous in a 3 m x 3 m x
/// 1.2 m volume, yaw turning, tilts up to ~17 deg; see `trajectory`) with
/// truth, ranges and IMU, drawn from the portable estimation::Rng so that a
/// seed gives the same log with any standard library.
SyntheticSurveyLog MakeSurveyLog(const SyntheticSurveyOptions& options);

struct SyntheticStaticImuOptions {
  std::uint32_t seed{1};
  double rate_hz{100.0};
  double initial_static{30.0};  ///< [s]
  int n_poses{30};
  double static_duration{4.0};  ///< [s] per pose
  double motion_duration{2.0};  ///< [s] per turn between poses
  double gravity_mps2{9.81};
  /// True sensor model: measured = matrix^-1 * true + bias + noise.
  Eigen::Matrix3d accel_matrix{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d accel_bias_mps2{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d gyro_matrix{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d gyro_bias_radps{Eigen::Vector3d::Zero()};
  double accel_noise_mps2{0.01};   ///< per sample
  double gyro_noise_radps{0.002};  ///< per sample
};

/// A multi-position static IMU session (imu.csv + log.yaml only): a static
/// start, then random orientations joined by smooth single-axis turns about
/// the IMU origin (so the specific force is gravity only).
io::FlightLog MakeStaticImuLog(const SyntheticStaticImuOptions& options);

}  // namespace quadsmc::calibration
