// The closed loop: plant + multi-rate zero-order-hold cascade controller.
// This is the product's hot loop: no heap allocation, no virtual dispatch and
// no I/O per step (the log buffer is reserved before the run).
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/core/metrics.h"
#include "quadsmc/core/scenario.h"

namespace quadsmc {

/// One row of the fixed-rate log.
struct LogRow {
  double t_s{0.0};              ///< time of the row [s]
  Vec3d p_WB{Vec3d::Zero()};    ///< position of B in W [m]
  Vec3d p_WD{Vec3d::Zero()};    ///< reference position (the paper's p_d) in W [m]
  Vec3d v_WB_W{Vec3d::Zero()};  ///< velocity of B in W, expressed in W [m/s]
  Vec3d e_p_W{Vec3d::Zero()};   ///< position error p_WD - p_WB, in W [m] (zero for attitude-only references)
  Vec3d e_R_B{Vec3d::Zero()};   ///< the controller's attitude error vector e_R, in B [-]
  Vec3d e_w_B{Vec3d::Zero()};   ///< the controller's angular-velocity error e_w, in B [rad/s]
  /// SMC sliding variables, outer (eq. 7, in W) and inner (eq. 21, in B); zero for PD and PID.
  Vec3d smc_s_outer_mps{Vec3d::Zero()}, smc_s_inner_radps{Vec3d::Zero()};
  Eigen::Vector4d q_WB{1, 0, 0, 0};  ///< w, x, y, z
  Vec4d u{Vec4d::Zero()};            ///< applied (T, M_B)
  Vec4d motor_thrusts_N{Vec4d::Zero()};  ///< thrusts the motors deliver at t [N] (lagged when the motors lag)
  /// Thrusts the ESCs are asked for from t on, after their clipping [N]: what a
  /// flight log records. Equal to motor_thrusts_N without motor dynamics.
  Vec4d motor_commands_N{Vec4d::Zero()};
  double tilt_rad{0.0};
  bool saturated{false};
};

/// Receives the log rows as the loop makes them (SimulationOptions::log_sink),
/// so that a long run's log need not be held in memory: a writer streams them
/// to a file and keeps only its buffer.
class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void Add(const LogRow& row) = 0;
};

struct SimulationOptions {
  bool record_log{false};
  double log_rate_hz{100.0};
  /// With record_log: the rows go to this sink, in time order, and
  /// SimulationResult::log stays empty. Not owned; it must outlive the run.
  LogSink* log_sink{nullptr};
  /// Re-project R_WB onto SO(3) once per outer period (off only to measure drift).
  bool reorthonormalise{true};
  /// false: the position errors' min, max, share_within_band and std_dev are
  /// not computed (reported as NaN), for a cost that reads none of them; every
  /// other metric is unchanged bit for bit. Simulations and reports keep the default.
  bool error_distribution_metrics{true};
};

/// What the estimators did in a `state: estimated` run: sensor
/// saturation, update bookkeeping and the estimate's error against the truth,
/// sampled at every UWB step. A control engineer reads it to tell a control
/// problem from an estimation problem.
struct EstimatorDiagnostics {
  long imu_samples{0};
  long gyro_clipped_samples{0};   ///< samples with some gyro axis at its full scale
  long accel_clipped_samples{0};  ///< same for the accelerometer
  long updates_accepted{0};       ///< EKF updates (positions or ranges) that passed the gate
  long updates_gated{0};          ///< rejected by the chi-square gate
  long max_consecutive_gated{0};  ///< longest run of rejected updates
  long multilateration_failures{0};
  long uwb_steps{0};
  double sum_sq_position_error_m2{0.0};     ///< sum over UWB steps of |p - p^|^2
  double sum_sq_velocity_error_m2ps2{0.0};  ///< |v - v^|^2
  double sum_sq_attitude_error_rad2{0.0};   ///< |Log(R^T R^)|^2 of the attitude the controller reads
  double sum_velocity_sigma_mps{0.0};       ///< sqrt(trace(P_vv) / 3), the EKF's own 1-sigma

  double GyroClippedShare() const { return imu_samples > 0 ? double(gyro_clipped_samples) / imu_samples : 0.0; }
  double AccelClippedShare() const { return imu_samples > 0 ? double(accel_clipped_samples) / imu_samples : 0.0; }
  double GatedShare() const {
    const long n = updates_accepted + updates_gated;
    return n > 0 ? double(updates_gated) / n : 0.0;
  }
  double PositionErrorRms() const { return uwb_steps > 0 ? std::sqrt(sum_sq_position_error_m2 / uwb_steps) : 0.0; }
  /// Per-axis RMS of the velocity error [m/s] (the 3-D RMS / sqrt(3)).
  double VelocityErrorRmsPerAxis() const {
    return uwb_steps > 0 ? std::sqrt(sum_sq_velocity_error_m2ps2 / (3.0 * uwb_steps)) : 0.0;
  }
  double AttitudeErrorRms() const { return uwb_steps > 0 ? std::sqrt(sum_sq_attitude_error_rad2 / uwb_steps) : 0.0; }
  double MeanVelocitySigma() const { return uwb_steps > 0 ? sum_velocity_sigma_mps / uwb_steps : 0.0; }
};

struct SimulationResult {
  bool diverged{false};
  double diverged_at_s{0.0};
  std::string divergence_reason;
  double planned_duration_s{0.0};
  RunMetrics metrics;
  RigidBodyState final_state;
  std::vector<LogRow> log;
  /// Set for `state: estimated` runs (and flights that record sensors).
  std::optional<EstimatorDiagnostics> estimation;
};

/// Runs a validated scenario. Never throws for a diverging run; it ends early
/// with diverged = true. Throws std::invalid_argument for an invalid scenario.
SimulationResult Simulate(const Scenario& scenario, const SimulationOptions& options = {});

}  // namespace quadsmc
