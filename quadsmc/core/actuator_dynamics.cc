#include "quadsmc/core/actuator_dynamics.h"

#include <algorithm>
#include <cmath>

namespace quadsmc {

bool HasActuatorDynamics(const VehicleParams& v) {
  const MotorDynamics& md = v.motor_dynamics;
  return md.time_constant_s > 0.0 || md.thrust_coefficient_N_per_radps2 > 0.0 || v.computation_delay_periods > 0;
}

ActuatorModel::ActuatorModel(const VehicleParams& vehicle, double control_period_s)
    : vehicle_(vehicle),
      mixer_(vehicle.arm_length_m, vehicle.yaw_moment_per_thrust_m),
      dt_(control_period_s),
      tau_(vehicle.motor_dynamics.time_constant_s),
      k_f_(vehicle.motor_dynamics.thrust_coefficient_N_per_radps2),
      delay_periods_(vehicle.computation_delay_periods) {}

ActuatorOutput ActuatorModel::Step(const Vec4d& u_commanded, ActuatorMemory* m) const {
  const auto delay = static_cast<std::size_t>(delay_periods_);
  if (!m->started) m->queue.assign(delay, u_commanded);
  Vec4d due = u_commanded;
  if (delay > 0) {
    due = m->queue[m->head];
    m->queue[m->head] = u_commanded;
    m->head = (m->head + 1) % delay;
  }
  // The ESC clips the thrust it is asked for; the motor then lags behind it.
  ActuatorOutput out = ApplyMotorLimits(mixer_, vehicle_, due);
  Vec4d target = out.motor_thrusts_N;
  if (rotor_speed_model()) {
    for (int i = 0; i < 4; ++i) {
      const double w_c = std::sqrt(std::max(0.0, target[i]) / k_f_);
      const double w_clipped = std::min(w_c, vehicle_.motor_dynamics.max_speed_radps);
      if (w_clipped != w_c) out.saturated = true;
      target[i] = w_clipped;
    }
  }
  if (tau_ > 0.0) {
    // The state at the end of the last period, by the exact solution over dt.
    m->state_start = m->started ? Vec4d(m->target + (m->state_start - m->target) * std::exp(-dt_ / tau_)) : target;
    m->decay_1ps = 1.0 / tau_;
  } else {
    m->state_start = target;
    m->decay_1ps = 0.0;
  }
  m->target = target;
  m->started = true;
  if (tau_ > 0.0 || rotor_speed_model()) {
    out.motor_thrusts_N = ThrustsAt(*m, 0.0);
    out.u_applied = mixer_.ToInputs(out.motor_thrusts_N);
  }
  return out;
}

Vec4d ActuatorModel::ThrustsAt(const ActuatorMemory& m, double s) const {
  Vec4d x = m.decay_1ps > 0.0 ? Vec4d(m.target + (m.state_start - m.target) * std::exp(-s * m.decay_1ps)) : m.target;
  if (!rotor_speed_model()) return x;
  return k_f_ * x.cwiseProduct(x);
}

Vec4d ActuatorModel::CommandedThrusts(const ActuatorMemory& m) const {
  if (!rotor_speed_model()) return m.target;
  return k_f_ * m.target.cwiseProduct(m.target);
}

Vec4d ActuatorModel::InputsAt(const ActuatorMemory& m, double s) const { return mixer_.ToInputs(ThrustsAt(m, s)); }

}  // namespace quadsmc
