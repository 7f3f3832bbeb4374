// The data of the vehicle identification: the held motor commands, the IMU
// split into short windows with the pose's velocity, and the commands' part of
// each window linearised in the motor lag. The first steps of
// RunVehicleIdentification (vehicle_identification.h), each testable alone.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadsmc/calibration/truth_interpolation.h"
#include "quadsmc/calibration/vehicle_identification.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

/// [s] the motor lag's linearisation point moves in steps above this (and the
/// first-order form is used below it: its error, O(tau^2 d2T/dt2), is then far
/// below the sigma of any flight); the exact lag is computed up to kMaxMotorLagS.
inline constexpr double kMotorLagStepS = 1e-4;
inline constexpr double kMaxMotorLagS = 0.5;

/// Zero-order-hold motor commands: exact integrals and local means.
class HeldCommands {
 public:
  /// Keeps a reference to `c` (at least one command, times never decreasing).
  explicit HeldCommands(const std::vector<io::MotorCommand>& c);

  double start() const { return c_.front().t_s; }
  /// The last command is held for one median period, not indefinitely.
  double end() const { return c_.back().t_s + period_; }
  double period() const { return period_; }  ///< [s] median spacing of the commands

  /// Integral of the held commands from start() to t (start() <= t <= end()) [N s].
  Eigen::Vector4d Cumulative(double t) const;
  /// Mean over [a, b] [N].
  Eigen::Vector4d Mean(double a, double b) const { return (Cumulative(b) - Cumulative(a)) / (b - a); }
  bool Covers(double a, double b) const { return a >= start() && b <= end(); }

 private:
  const std::vector<io::MotorCommand>& c_;
  std::vector<Eigen::Vector4d> cum_;
  double period_{0.0};
};

/// The thrusts a first-order motor lag tau dT_app/dt = T_cmd - T_app makes of
/// the held commands `c`, as held values again: each entry is the exact mean of
/// the lagged thrust over its hold interval (the last one lasts `period_s`),
/// starting settled on the first command as the plant does.
std::vector<io::MotorCommand> LaggedCommands(const std::vector<io::MotorCommand>& c, double period_s, double tau_s);

/// The time steps of one identification: the IMU and pose periods, the
/// velocity's difference half-width and the window length.
struct WindowSampling {
  double dt_imu_s{};   ///< median IMU period
  double dt_pose_s{};  ///< median pose period
  double h_s{};        ///< half-width of the central difference that gives the velocity
  double smooth_s{};   ///< half-width of the command means at a window's ends
  int n{};             ///< IMU samples per window
};

/// Measures the sampling of `log` (IMU, truth) for windows of `o.window_s`;
/// `dir` names the log in the error of an IMU without time spacing.
WindowSampling MeasureSampling(const io::FlightLog& log, const HeldCommands& cmd, const VehicleIdOptions& o,
                               const std::string& dir);

/// Mean specific force and drag regressor of one window, and its commands' part.
struct ForceWindow {
  double t0{}, t1{};  ///< [s] the window's IMU sample times
  Eigen::Vector3d a_mean;
  Eigen::Vector3d v_mean;  ///< [m/s] mean velocity in the drag's frame (B or W)
  double u_mean{}, u_rate{};
  Eigen::Matrix3d A;
};

/// Mean angular acceleration and rate products of one window, and its commands' part.
struct MomentWindow {
  double m0{}, m1{};  ///< [s] the middles of the end gyro samples' intervals
  Eigen::Vector3d dw_rate, w_mean;
  Eigen::Matrix3d P;
  Eigen::Vector4d T_mean{Eigen::Vector4d::Zero()}, T_rate{Eigen::Vector4d::Zero()};
};

struct IdentificationWindows {
  std::vector<ForceWindow> force;
  std::vector<MomentWindow> moment;  ///< one per force window, same order
  int dropped{};                     ///< windows over an IMU or pose gap, or without commands
};

/// The velocity of the pose at t by central difference over +-h_s; nullopt
/// where the pose is missing.
std::optional<Eigen::Vector3d> PoseVelocity(const TruthInterpolator& pose, double t, double h_s);

/// Splits the IMU into windows of `s.n` samples that the commands and the pose
/// cover; their commands' part is written by LineariseCommands.
IdentificationWindows BuildWindows(const std::vector<io::ImuSample>& imu, const HeldCommands& cmd,
                                   const TruthInterpolator& pose, const WindowSampling& s, const VehicleIdOptions& o);

/// Writes the commands' part of every window (u_mean, u_rate; T_mean, T_rate),
/// linear in the motor lag tau around tau0_s, in the residuals' form
/// mean - tau rate. At tau0_s <= 0 the first-order form of the lag; otherwise
/// the exactly lagged commands and their derivative in tau.
void LineariseCommands(const HeldCommands& cmd, const std::vector<io::MotorCommand>& motors, double smooth_s,
                       double tau0_s, IdentificationWindows& w);

/// Per-axis white-noise sigma of the pose positions [m] from 4th differences.
Eigen::Vector3d PositionNoiseSigma(const std::vector<io::TruthPose>& truth);

}  // namespace quadsmc::calibration
