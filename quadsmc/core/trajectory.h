// Reference trajectories: position and yaw with their time derivatives up to
// snap (for flatness feedforward), or an attitude-only reference (eq. 35).
#pragma once

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "quadsmc/core/so3.h"

namespace quadsmc {

/// Flat outputs of the quadrotor and their derivatives: the desired position of
/// B's origin (the origin of the desired frame D) in W, and the desired yaw.
struct FlatReference {
  Vec3d p_WD{Vec3d::Zero()};    ///< desired position p_d [m]
  Vec3d v_WD_W{Vec3d::Zero()};  ///< its velocity, expressed in W [m/s]
  Vec3d a_WD_W{Vec3d::Zero()};  ///< acceleration [m/s^2]
  Vec3d j_WD_W{Vec3d::Zero()};  ///< jerk [m/s^3]
  Vec3d s_WD_W{Vec3d::Zero()};  ///< snap [m/s^4]
  double yaw_rad{0.0};          ///< psi_d [rad]
  double yaw_rate_radps{0.0};   ///< d psi_d / dt [rad/s]
  double yaw_acc_radps2{0.0};   ///< d^2 psi_d / dt^2 [rad/s^2]
};

/// Desired attitude with its rates, expressed in D.
struct AttitudeReference {
  Mat3d R_WD{Mat3d::Identity()};
  Vec3d w_WD_D{Vec3d::Zero()};   ///< [rad/s]
  Vec3d dw_WD_D{Vec3d::Zero()};  ///< [rad/s^2]
};

/// p_d = (r cos(w t), r sin(w t), z0 + climb t), yaw = yaw_rate t (Section 4.2.1).
struct HelixTrajectory {
  double radius_m{1.0};
  double omega_radps{1.0};
  double z0_m{1.0};
  double climb_mps{0.2};
  double yaw_rate_radps{M_PI};
};

/// A circle in a vertical plane: p_d = c + r (cos(w t) u + sin(w t) e3), u the
/// horizontal in-plane axis at angle `plane_azimuth` from x (0: the x-z plane).
struct VerticalCircleTrajectory {
  Vec3d center_W{0.0, 0.0, 1.0};
  double radius_m{1.0};
  double omega_radps{1.0};
  double plane_azimuth_rad{0.0};
  double yaw_rad{0.0};
};

/// Piecewise-linear path through corners at constant speed (the rectangle of
/// eq. 36 as corrected in docs/errata.md E4). The velocity jumps at the corners.
struct PolylineTrajectory {
  std::vector<double> t_s;       ///< corner times, increasing, t_s[0] = start
  std::vector<Vec3d> corners_W;  ///< one per time
  double yaw_rate_radps{0.0};    ///< yaw = yaw_rate t
};

/// Constant set point, optionally stepping to a second one at t_step.
struct HoverStepTrajectory {
  Vec3d p0_W{0.0, 0.0, 1.0};
  Vec3d p1_W{0.0, 0.0, 1.0};
  double t_step_s{0.0};
  double yaw0_rad{0.0};
  double yaw1_rad{0.0};
};

/// Rest-to-rest polynomial segments between timed waypoints: minimum-jerk
/// (quintic, zero velocity and acceleration at each waypoint) or minimum-snap
/// (septic, zero velocity, acceleration and jerk at each waypoint).
struct WaypointTrajectory {
  std::vector<double> t_s;
  std::vector<Vec3d> p_WD;  ///< desired position at each time [m]
  std::vector<double> yaw_rad;
  bool minimum_snap{false};
};

/// A sampled path (t, x, y, z, yaw) interpolated with natural cubic splines
/// per coordinate; the second derivative is continuous, jerk piecewise constant.
class SampledTrajectory {
 public:
  /// Columns of equal length >= 2, t strictly increasing.
  SampledTrajectory(std::vector<double> t_s, const std::vector<Vec3d>& p_WD, const std::vector<double>& yaw_rad);
  FlatReference Evaluate(double t) const;
  double start_time() const { return t_.front(); }
  double end_time() const { return t_.back(); }
  /// The knots the splines were fitted to (what a writer needs to rebuild it exactly).
  const std::vector<double>& knot_times_s() const { return t_; }
  Vec3d knot_p_WD(std::size_t i) const { return Vec3d(x_.y[i], y_.y[i], z_.y[i]); }
  double knot_yaw_rad(std::size_t i) const { return yaw_.y[i]; }

 private:
  struct Spline {
    std::vector<double> y, m;  // values and second derivatives at the knots
  };
  static Spline Fit(const std::vector<double>& t, const std::vector<double>& y);
  void EvalSpline(const Spline& s, double t, double out[4]) const;
  std::vector<double> t_;
  Spline x_, y_, z_, yaw_;
};

/// Attitude-only reference of eq. (35). The printed matrix has det = -1
/// (docs/errata.md E3); `printed_improper` reproduces it, otherwise the proper
/// R_d = Rz(pi t) Rx(-pi/2) is used.
struct AttitudeOnlyTrajectory {
  bool printed_improper{false};
};

using TrajectoryVariant = std::variant<HelixTrajectory, VerticalCircleTrajectory, PolylineTrajectory,
                                       HoverStepTrajectory, WaypointTrajectory, SampledTrajectory,
                                       AttitudeOnlyTrajectory>;

/// A reference trajectory: a value type dispatched with std::visit.
class Trajectory {
 public:
  Trajectory() : impl_(HoverStepTrajectory{}) {}
  explicit Trajectory(TrajectoryVariant impl, std::string name = "") : impl_(std::move(impl)), name_(std::move(name)) {}

  FlatReference Evaluate(double t) const;
  /// p_d(t) alone (what the metrics need at the inner rate); equals Evaluate(t).p_WD.
  Vec3d EvaluatePosition(double t) const;
  /// True for the attitude-only reference: no position is tracked.
  bool attitude_only() const { return std::holds_alternative<AttitudeOnlyTrajectory>(impl_); }
  /// Desired attitude of an attitude-only reference (identity otherwise).
  AttitudeReference EvaluateAttitude(double t) const;
  const std::string& name() const { return name_; }
  const TrajectoryVariant& impl() const { return impl_; }

 private:
  TrajectoryVariant impl_;
  std::string name_;
};

/// p_d(k dt) at every step k of a multi-rate loop, for the metrics between
/// outer steps. The periodic references (helix, vertical circle) pay one
/// sincos per outer period: at step k = k0 + j (k0 a multiple of
/// steps_per_outer) the phase w k dt is w k0 dt advanced by w j dt through the
/// angle-addition formulas, with cos and sin of w j dt tabulated once. The
/// result is a function of k alone (the cached phase of k0 is a cache, not
/// state) and differs from EvaluatePosition(k dt) by a few ulps of the radius.
/// Other references call EvaluatePosition.
class InnerRatePositions {
 public:
  InnerRatePositions(const Trajectory& trajectory, double dt_s, int steps_per_outer);
  /// p_d at t = k dt [m].
  Vec3d At(long k);

 private:
  const Trajectory& trajectory_;
  const double dt_s_;
  const long steps_per_outer_;
  double omega_radps_{0.0};
  bool periodic_{false};
  std::vector<double> cos_j_, sin_j_;  ///< cos, sin of w j dt, j < steps_per_outer
  long k0_{-1};                        ///< outer step whose phase is cached
  double cos0_{1.0}, sin0_{0.0};       ///< cos, sin of w k0 dt
};

/// The paper's trajectories (Section 4.2.1, eq. 36 corrected by docs/errata.md E4).
Trajectory PaperHelix();
Trajectory PaperVerticalCircle();
Trajectory PaperRectangle();
Trajectory PaperAttitudeReference(bool printed_improper);

}  // namespace quadsmc
