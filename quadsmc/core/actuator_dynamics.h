// What makes a real airframe's actuation differ from the ideal one of eq. (5),
// Xia et al. 2017: a computation delay of whole control periods between the
// state a command is computed from and its actuation, and per-motor
// first-order dynamics, either on thrust or on rotor speed (T = k_f w^2) with a
// speed limit. All are off by default; then the loop keeps its ideal path.
//
// Motor states are advanced by the exact zero-order-hold solution of the lag,
// not integrated with the rigid body (docs/simulation.md, "Motor dynamics"):
// over one control period the command c is held, so x' = (c - x) / tau has
//   x(t_k + s) = c + (x_k - c) exp(-s / tau),   0 <= s <= dt,
// which is exact for any tau > 0 (also tau < dt, where RK4 on the same ODE
// would be unstable), and the rigid-body RK4 reads the thrust at its stage
// times from this closed form.
#pragma once

#include <vector>

#include "quadsmc/core/vehicle.h"

namespace quadsmc {

/// True when the vehicle has any actuation effect on (motor lag or a
/// computation delay); false: the ideal, instantaneous actuation of eq. (5).
bool HasActuatorDynamics(const VehicleParams& vehicle);

/// Memory of the actuators over a run: the queue of delayed commands and the
/// motor states at the start of the current control period.
struct ActuatorMemory {
  bool started{false};
  std::vector<Vec4d> queue;          ///< ring of the last computation_delay_periods commands [u1 N, u2..u4 N m]
  std::size_t head{0};               ///< index of the oldest queued command
  Vec4d state_start{Vec4d::Zero()};  ///< motor thrust [N] or rotor speed [rad/s] at the period's start
  Vec4d target{Vec4d::Zero()};       ///< what the motors settle to under the held command (same unit)
  double decay_1ps{0.0};             ///< tau > 0: 1 / tau [1/s]; 0: no lag
};

/// The actuators of one vehicle at one control period dt. Immutable; the
/// memory it advances is an explicit ActuatorMemory.
class ActuatorModel {
 public:
  ActuatorModel(const VehicleParams& vehicle, double control_period_s);

  /// Takes the command computed this period, applies the one due now (delayed
  /// by computation_delay_periods; the first command fills the queue, as if
  /// the controller had been running before t = 0) and sets the held command
  /// for the period. Returns what acts at the period's start: the applied
  /// inputs, motor thrusts and whether the ESC clipped the command.
  ActuatorOutput Step(const Vec4d& u_commanded, ActuatorMemory* memory) const;

  /// Applied inputs u = A T(s) at time s in [0, dt] into the current period.
  Vec4d InputsAt(const ActuatorMemory& memory, double s) const;

  /// Motor thrusts [N] at time s into the current period.
  Vec4d ThrustsAt(const ActuatorMemory& memory, double s) const;

  /// Thrusts [N] the motors are driven towards in the current period: the
  /// command due now after the ESC's clipping (and the speed limit).
  Vec4d CommandedThrusts(const ActuatorMemory& memory) const;

 private:
  bool rotor_speed_model() const { return k_f_ > 0.0; }

  const VehicleParams vehicle_;
  const MotorMixer mixer_;
  const double dt_;
  const double tau_;
  const double k_f_;
  const int delay_periods_;
};

}  // namespace quadsmc
