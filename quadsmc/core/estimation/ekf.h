// Error-state EKF for UWB/IMU fusion: the filter of Section 5.1 of Xia et
// al. 2017 (state (p, v, q, b_a, b_g), eqs. 42-47, Algorithm 1), written in
// error-state form with a Joseph-form update.
//
// Nominal state x = (p_WB, v_WB_W, q_WB, b_a, b_g) (16 numbers, as the paper's).
// Error state dx = (dp, dv, dtheta, db_a, db_g) (15 numbers) with
//   p = p^ + dp, v = v^ + dv, R_WB = R^_WB Exp(dtheta)  (dtheta in B),
//   b_a = b_a^ + db_a, b_g = b_g^ + db_g.
// The covariance P lives on dx: 15x15 and full rank, where the paper's 16x16
// quaternion covariance is singular along the unit-norm constraint.
//
// Propagation (eq. 46 with the attitude integrated exactly for constant rate):
//   f = a_m - b_a, w = g_m - b_g, a_W = R f - g e3
//   p+ = p + v T + a_W T^2/2,  v+ = v + a_W T,  q+ = q (x) Exp(w T),  b+ = b.
// Updates: UWB position of the tag z = p + R tag_offset_B_m (eq. 47), or one
// range z = |p + R tag_offset_B_m - p_WA| + range_bias_m (tightly coupled).
// Every step is allocation-free (fixed-size Eigen).
#pragma once

#include <limits>
#include <numbers>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadsmc/core/estimation/antenna_anisotropy.h"
#include "quadsmc/core/estimation/imu_model.h"

namespace quadsmc::estimation {

inline constexpr int kErrorStateDim = 15;
/// Offsets of the blocks of the error state.
inline constexpr int kIdxP = 0;
inline constexpr int kIdxV = 3;
inline constexpr int kIdxTheta = 6;
inline constexpr int kIdxBa = 9;
inline constexpr int kIdxBg = 12;

using ErrorVec = Eigen::Matrix<double, kErrorStateDim, 1>;
using ErrorCov = Eigen::Matrix<double, kErrorStateDim, kErrorStateDim>;
/// Noise vector n = (n_a, n_g, w_ba, w_bg) of one step (the paper's w_k, same order).
using NoiseJacobian = Eigen::Matrix<double, kErrorStateDim, 12>;
using PositionJacobian = Eigen::Matrix<double, 3, kErrorStateDim>;
using RangeJacobian = Eigen::Matrix<double, 1, kErrorStateDim>;

struct EkfParams {
  double gyro_noise_density{0.005 * std::numbers::pi / 180.0};  ///< sigma_wg [rad/s/sqrt(Hz)]
  double accel_noise_density{400e-6 * 9.80665};                 ///< sigma_wa [m/s^2/sqrt(Hz)]
  double gyro_bias_random_walk{3.0e-5};                         ///< sigma_wbg [rad/s^2/sqrt(Hz)]
  double accel_bias_random_walk{1.0e-3};                        ///< sigma_wba [m/s^3/sqrt(Hz)]
  double imu_rate_hz{1000.0};         ///< rate of the IMU samples; each carries noise density^2 * rate
  double gravity_mps2{9.81};
  Vec3d tag_offset_B_m{Vec3d::Zero()};  ///< UWB tag lever arm in B [m]
  /// The tag antenna's direction-dependent range bias c . Y2(u_T) [m]
  /// (antenna_anisotropy.h), added to every predicted range; zero: none.
  AnisotropyCoefficients tag_anisotropy_B_m{AnisotropyCoefficients::Zero()};
  /// Updates whose normalised innovation squared exceeds this are rejected
  /// (chi-square gate); infinity accepts everything.
  double nis_gate{std::numeric_limits<double>::infinity()};
  /// Sensor output limits [rad/s], [m/s^2]: an axis that reads at or beyond
  /// its limit is clipped, the true value lies somewhere past it. That step
  /// then carries extra white noise of 1-sigma *_clipped_sigma on the axis
  /// (instead of trusting a reading that is wrong by an unknown amount).
  /// Infinity: the sensor never clips. FromImuSpec: the largest output and
  /// 10 % of the full scale.
  double gyro_clip_radps{std::numeric_limits<double>::infinity()};
  double accel_clip_mps2{std::numeric_limits<double>::infinity()};
  double gyro_clipped_sigma_radps{0.0};
  double accel_clipped_sigma_mps2{0.0};

  /// Noise parameters matching an ImuModel's spec (what a calibrated filter would use).
  static EkfParams FromImuSpec(const ImuSpec& spec);
};

/// Filter memory: nominal state and error covariance.
struct EkfState {
  double t_s{0.0};                                          ///< time of the estimate
  Vec3d p_WB{Vec3d::Zero()};                                ///< [m]
  Vec3d v_WB_W{Vec3d::Zero()};                              ///< [m/s]
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};  ///< unit, Hamilton
  Vec3d b_a{Vec3d::Zero()};                                 ///< accelerometer bias [m/s^2]
  Vec3d b_g{Vec3d::Zero()};                                 ///< gyro bias [rad/s]
  ErrorCov P{ErrorCov::Identity()};                         ///< covariance of dx

  Mat3d R_WB() const { return q_WB.toRotationMatrix(); }
};

/// 1-sigma of the initial error, per block.
struct EkfInitialSigmas {
  double p_m{0.1};         ///< position [m]
  double v_mps{0.1};       ///< velocity [m/s]
  double theta_rad{0.05};  ///< attitude error angle [rad]
  double b_a_mps2{0.1};    ///< accelerometer bias [m/s^2]
  double b_g_radps{0.02};  ///< gyro bias [rad/s]
};

struct EkfUpdateResult {
  bool accepted{false};
  double nis{0.0};  ///< normalised innovation squared y^T S^-1 y
};

class Ekf {
 public:
  explicit Ekf(const EkfParams& params = EkfParams{});

  EkfState InitialState(double t_s, const Vec3d& p_WB, const Vec3d& v_WB_W, const Eigen::Quaterniond& q_WB,
                        const EkfInitialSigmas& sigmas = EkfInitialSigmas{}) const;

  /// Propagates over dt [s] with the IMU sample taken at the start of the
  /// interval (held constant, as eq. 46 does). Allocation-free.
  void Predict(EkfState* state, const ImuSample& imu, double dt) const;

  /// Fuses a tag position z_W [m] with covariance R_z [m^2] (eq. 47), e.g.
  /// from Multilaterate. Joseph form; allocation-free.
  EkfUpdateResult UpdatePosition(EkfState* state, const Vec3d& z_W, const Mat3d& R_z) const;

  /// Fuses one two-way range range_m [m] to the anchor at p_WA, with a known
  /// range bias range_bias_m [m] and noise variance variance_m2 [m^2]. Allocation-free.
  EkfUpdateResult UpdateRange(EkfState* state, const Vec3d& p_WA, double range_m, double range_bias_m,
                              double variance_m2) const;

  // --- Pieces, public for tests and for callers who compose their own filter.

  /// The nominal propagation (no covariance).
  void PropagateNominal(EkfState* state, const ImuSample& imu, double dt) const;
  /// F = J_dx+_dx: Jacobian of the propagated error with respect to the error before.
  ErrorCov TransitionJacobian(const EkfState& state, const ImuSample& imu, double dt) const;
  /// G = J_dx+_n with n = (n_a, n_g, w_ba, w_bg) the per-step noise.
  NoiseJacobian NoiseInputJacobian(const EkfState& state, const ImuSample& imu, double dt) const;
  /// Per-axis variance of one sample's white noise, (gyro, accel): the
  /// density^2 * rate, plus *_clipped_sigma^2 on each clipped axis.
  std::pair<Vec3d, Vec3d> SampleNoiseVariance(const ImuSample& imu) const;
  /// Q_d = G diag(cov n) G^T.
  ErrorCov DiscreteProcessNoise(const EkfState& state, const ImuSample& imu, double dt) const;
  /// Predicted tag position p + R tag_offset_B_m and H = J_z_dx.
  Vec3d PredictTagPosition(const EkfState& state, PositionJacobian* H) const;
  /// Predicted range |p + R o - p_WA| + range_bias_m + c . Y2(u_T) and H = J_r_dx.
  double PredictRange(const EkfState& state, const Vec3d& p_WA, double range_bias_m, RangeJacobian* H) const;

  /// x <- x (+) dx, with the quaternion renormalised.
  static void Inject(const ErrorVec& dx, EkfState* state);
  /// a (-) b: the dx with a = b (+) dx (dtheta = Log(R_b^T R_a)).
  static ErrorVec Difference(const EkfState& a, const EkfState& b);

  const EkfParams& params() const { return params_; }

 private:
  template <int M>
  EkfUpdateResult JosephUpdate(EkfState* state, const Eigen::Matrix<double, M, 1>& innovation,
                               const Eigen::Matrix<double, M, kErrorStateDim>& H,
                               const Eigen::Matrix<double, M, M>& R) const;

  const EkfParams params_;
};

}  // namespace quadsmc::estimation
