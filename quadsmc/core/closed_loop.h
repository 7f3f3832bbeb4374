// The closed-loop simulation loop, templated on the flight controller so that
// the C++ cascade and the exported C controller (software-in-the-loop) run the
// same plant, disturbances, metrics and log. Include only where a custom
// controller is simulated; everyone else calls Simulate() (quadsmc/core/simulator.h).
//
// FlightController concept:
//   using Memory = ...;                                  // default-constructible
//   void OuterStep(double t, const RigidBodyState&, const FlatReference&, Memory*) const;
//   void AttitudeOnlyStep(double t, const AttitudeReference&, Memory*) const;
//   CascadeCommand InnerStep(double t, const RigidBodyState&, Memory*) const;
// Every step takes the memory it may change by pointer: a controller whose inner
// step advances state (an estimator, a C controller's step counter) changes it
// there, with no `mutable` members. The controller object itself stays const.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <boost/numeric/odeint/integrate/integrate_adaptive.hpp>
#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include "quadsmc/core/actuator_dynamics.h"
#include "quadsmc/core/cpu_dispatch.h"
#include "quadsmc/core/plant_algebra.h"
#include "quadsmc/core/simulator.h"

namespace quadsmc {
namespace closed_loop_detail {

inline Eigen::Vector4d QuaternionWxyz(const Mat3d& R) {
  const Eigen::Quaterniond q(R);
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

inline void ReorthonormaliseFlat(PlantVector& x) {
  Mat3d R_WB;
  R_WB << x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13], x[14];
  R_WB = ReorthonormaliseStep(R_WB);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) x[6 + 3 * r + c] = R_WB(r, c);
  }
}

/// The loop's step counts, from the scenario's rates and duration.
struct LoopSchedule {
  double dt_s;      ///< control (inner) period
  int outer_every;  ///< inner steps per outer step
  long n_steps;     ///< inner steps in the run
  long log_every;   ///< inner steps per log row; 0: no log
};

inline LoopSchedule MakeLoopSchedule(const Scenario& sc, const SimulationOptions& opt) {
  LoopSchedule s;
  s.dt_s = 1.0 / sc.rates.inner_hz;
  s.outer_every = static_cast<int>(std::lround(sc.rates.inner_hz / sc.rates.outer_hz));
  s.n_steps = std::lround(sc.duration_s * sc.rates.inner_hz);
  s.log_every = opt.record_log ? std::max(1L, std::lround(sc.rates.inner_hz / opt.log_rate_hz)) : 0;
  return s;
}

/// The vehicle as flown: its mass and inertia after the scenario's model
/// changes so far (the controller keeps its nominal model).
struct TruePlant {
  double mass_kg;
  Mat3d inertia_B_kgm2;
  QuadrotorPlant plant;
  std::size_t next_model_step = 0;  ///< index of the first model change not yet applied
};

inline QuadrotorPlant MakeTruePlant(const VehicleParams& veh, double mass_kg, const Mat3d& inertia_B_kgm2) {
  return QuadrotorPlant(
      MakePlantParams(mass_kg, inertia_B_kgm2, veh.drag_Ns_per_m, veh.gravity_mps2, veh.rotor_drag_B_Ns_per_m));
}

inline TruePlant MakeTruePlant(const VehicleParams& veh) {
  return TruePlant{veh.mass_kg, veh.inertia_B_kgm2, MakeTruePlant(veh, veh.mass_kg, veh.inertia_B_kgm2)};
}

/// Applies the model changes due by time t.
[[gnu::always_inline]] inline void ApplyModelSteps(const std::vector<ModelStep>& steps, const VehicleParams& veh,
                                                   double t, TruePlant* true_plant) {
  TruePlant& p = *true_plant;
  while (p.next_model_step < steps.size() && steps[p.next_model_step].t_s <= t + 1e-12) {
    const ModelStep& ms = steps[p.next_model_step++];
    if (ms.kind == ModelStep::Kind::kMass) {
      p.mass_kg += ms.mass_delta_kg;
    } else {
      p.inertia_B_kgm2 *= 1.0 + ms.inertia_delta_fraction;
    }
    p.plant = MakeTruePlant(veh, p.mass_kg, p.inertia_B_kgm2);
  }
}

/// The plant's right-hand side without external force or torque, as an
/// odeint system: the input is held over the step (zero-order hold).
template <bool kDiagonalInertia>
struct UndisturbedRhs {
  const QuadrotorPlant& plant;
  const PlantInput<double>& input;
  [[gnu::always_inline]] void operator()(const PlantVector& x, PlantVector& dxdt, double /*t*/) const {
    plant.DerivativesFast<kDiagonalInertia, false>(x, input, dxdt);
  }
};

/// The general right-hand side, with the disturbances evaluated at each stage
/// time; the adaptive Dormand-Prince path and disturbed RK4 runs use it.
struct DisturbedRhs {
  const QuadrotorPlant& plant;
  const PlantInput<double>& input;
  const Disturbances& disturbances;
  bool no_disturbance;
  [[gnu::always_inline]] void operator()(const PlantVector& xs, PlantVector& dxdt, double t) const {
    if (no_disturbance) {
      if (plant.diagonal_inertia()) {
        plant.DerivativesFast<true, false>(xs, input, dxdt);
      } else {
        plant.DerivativesFast<false, false>(xs, input, dxdt);
      }
      return;
    }
    PlantInput<double> u = input;
    u.force_ext_W_N = disturbances.ForceW(t);
    u.torque_ext_B_Nm = disturbances.TorqueB(t);
    if (plant.diagonal_inertia()) {
      plant.DerivativesFast<true, true>(xs, u, dxdt);
    } else {
      plant.DerivativesFast<false, true>(xs, u, dxdt);
    }
  }
};

/// The right-hand side with motor lag and delay: the applied inputs follow
/// the motors through the period that started at t_period_s; it sets the held
/// input at each stage time and then evaluates `system`.
struct LaggedRhs {
  const ActuatorModel& actuators;
  const ActuatorMemory& actuator_memory;
  double t_period_s;
  PlantInput<double>& input;
  const DisturbedRhs& system;
  [[gnu::always_inline]] void operator()(const PlantVector& xs, PlantVector& dxdt, double t) const {
    const Vec4d u = actuators.InputsAt(actuator_memory, t - t_period_s);
    input.thrust_N = u[0];
    input.moment_B_Nm = u.tail<3>();
    system(xs, dxdt, t);
  }
};

/// `substeps` RK4 steps of length h from time t, the baseline build.
template <class Stepper, class Rhs>
[[gnu::flatten]] void Rk4Steps(Stepper& rk4, Rhs rhs, PlantVector& x, double t, double h, int substeps) {
  for (int j = 0; j < substeps; ++j) rk4.do_step(rhs, x, t + j * h, h);
}

#if QUADSMC_HAS_AVX2_CLONES
/// The same steps built for AVX2 (quadsmc/core/cpu_dispatch.h): bit for bit the same result.
template <class Stepper, class Rhs>
QUADSMC_AVX2_CLONE void Rk4StepsAvx2(Stepper& rk4, Rhs rhs, PlantVector& x, double t, double h, int substeps) {
  for (int j = 0; j < substeps; ++j) rk4.do_step(rhs, x, t + j * h, h);
}
#endif

/// `substeps` RK4 steps, in the AVX2 build when `avx2` (the plant step is most
/// of a run's instructions; the same result either way).
template <class Stepper, class Rhs>
[[gnu::always_inline]] inline void DispatchedRk4Steps(Stepper& rk4, Rhs rhs, PlantVector& x, double t, double h,
                                                      int substeps, [[maybe_unused]] bool avx2) {
#if QUADSMC_HAS_AVX2_CLONES
  if (avx2) {
    Rk4StepsAvx2(rk4, rhs, x, t, h, substeps);
    return;
  }
#endif
  Rk4Steps(rk4, rhs, x, t, h, substeps);
}

/// The integrators of the plant over one control period and what they read
/// besides the state: the true plant, the held input, the disturbances and the
/// motor model.
template <class Rk4, class Dopri>
struct PlantIntegrator {
  Rk4& rk4;
  Dopri& dopri;
  const Scenario& sc;
  const DisturbedRhs& system;
  const ActuatorModel& actuators;
  bool lagged;          ///< the motors have a time constant
  int lagged_substeps;  ///< RK4 steps per period when lagged

  /// Advances x over the control period [t, t + dt].
  [[gnu::always_inline]] void Advance(PlantVector& x, double t, double dt, const ActuatorMemory& actuator_memory,
                                      PlantInput<double>& input, bool avx2) const {
    namespace odeint = boost::numeric::odeint;
    if (lagged) {
      const LaggedRhs system_lagged{actuators, actuator_memory, t, input, system};
      if (sc.integrator == IntegratorKind::kRk4) {
        const double h = dt / lagged_substeps;
        for (int j = 0; j < lagged_substeps; ++j) rk4.do_step(system_lagged, x, t + j * h, h);
      } else {
        odeint::integrate_adaptive(dopri, system_lagged, x, t, t + dt, dt);
      }
    } else if (sc.integrator == IntegratorKind::kRk4) {
      AdvanceRk4(x, t, dt / sc.rates.substeps, avx2);
    } else {
      odeint::integrate_adaptive(dopri, system, x, t, t + dt, dt);
    }
  }

 private:
  /// Undisturbed RK4 steps, the common case: the right-hand side is chosen once
  /// per plant step (not once per stage), and each variant is a stateless
  /// functor the stepper inlines. Same arithmetic as `system`, bit for bit.
  [[gnu::always_inline]] void AdvanceRk4(PlantVector& x, double t, double h, bool avx2) const {
    const int n = sc.rates.substeps;
    if (!system.no_disturbance) {
      DispatchedRk4Steps(rk4, system, x, t, h, n, avx2);
    } else if (system.plant.diagonal_inertia()) {
      DispatchedRk4Steps(rk4, UndisturbedRhs<true>{system.plant, system.input}, x, t, h, n, avx2);
    } else {
      DispatchedRk4Steps(rk4, UndisturbedRhs<false>{system.plant, system.input}, x, t, h, n, avx2);
    }
  }
};

/// The RK4 steps per control period with motor lag: RK4 samples the thrust at
/// three points of each step, and a lag faster than the step would be seen at
/// the wrong weight, so such steps are split until each is at most tau / 2
/// (docs/simulation.md, "Motor dynamics").
inline int LaggedSubsteps(const Scenario& sc, double dt_s) {
  const double tau_s = sc.vehicle.motor_dynamics.time_constant_s;
  if (!(tau_s > 0.0)) return sc.rates.substeps;
  return std::max(sc.rates.substeps, static_cast<int>(std::ceil(2.0 * dt_s / tau_s - 1e-9)));
}

/// True when every entry of the state is finite.
[[gnu::always_inline]] inline bool IsFinite(const RigidBodyState& s) {
  return std::isfinite(s.p_WB.sum() + s.v_WB_W.sum() + s.R_WB.sum() + s.w_WB_B.sum());
}

/// The reference at step k: in full (with derivatives) at outer steps, where
/// the position loop reads it; only p_d between them, for the metrics.
[[gnu::always_inline]] inline void UpdateReference(const Trajectory& trajectory, InnerRatePositions* inner_positions,
                                                   long k, double t, bool outer_step, FlatReference* ref) {
  if (outer_step) {
    *ref = trajectory.Evaluate(t);
  } else {
    ref->p_WD = inner_positions->At(k);
  }
}

/// The controller at time t: the outer loop (or the attitude reference) at
/// outer steps, then the inner loop, whose command it returns.
template <class FlightController>
[[gnu::always_inline]] inline CascadeCommand ControllerStep(const FlightController& fc, const Trajectory& trajectory,
                                                            bool attitude_only, double t, const RigidBodyState& state,
                                                            const FlatReference& ref, bool outer_step,
                                                            typename FlightController::Memory* memory) {
  if (outer_step) {
    if (attitude_only) {
      fc.AttitudeOnlyStep(t, trajectory.EvaluateAttitude(t), memory);
    } else {
      fc.OuterStep(t, state, ref, memory);
    }
  }
  return fc.InnerStep(t, state, memory);
}

/// The motors' model between the controller and the plant.
struct Motors {
  const VehicleParams& vehicle;
  const MotorMixer mixer;
  const bool actuated;  ///< motor lag or computation delay (quadsmc/core/actuator_dynamics.h)
  const ActuatorModel actuators;

  /// What the motors apply for the command u_cmd. Without lag, delay or limits the
  /// mixer's per-motor thrusts are read only by the log: a step that writes no
  /// row (`log_row` false) passes the command through (the same u_applied).
  [[gnu::always_inline]] ActuatorOutput Apply(const Vec4d& u_cmd, bool log_row, ActuatorMemory* memory) const {
    if (actuated) return actuators.Step(u_cmd, memory);
    if (vehicle.motor_limits_enabled || log_row) return ApplyMotorLimits(mixer, vehicle, u_cmd);
    return ActuatorOutput{u_cmd, Vec4d::Zero(), false};
  }
};

inline Motors MakeMotors(const VehicleParams& veh, double dt_s) {
  return Motors{veh, MotorMixer(veh.arm_length_m, veh.yaw_moment_per_thrust_m), HasActuatorDynamics(veh),
                ActuatorModel(veh, dt_s)};
}

/// The log row of time t.
inline LogRow MakeLogRow(double t, const RigidBodyState& state, const Vec3d& p_WD, const Vec3d& e_p_W,
                         const CascadeCommand& cmd, const ActuatorOutput& act, const Vec4d& motor_commands_N) {
  LogRow row;
  row.t_s = t;
  row.p_WB = state.p_WB;
  row.p_WD = p_WD;
  row.v_WB_W = state.v_WB_W;
  row.e_p_W = e_p_W;
  row.e_R_B = cmd.e_R;
  row.e_w_B = cmd.e_w;
  row.smc_s_outer_mps = cmd.smc_s_outer_mps;
  row.smc_s_inner_radps = cmd.smc_s_inner_radps;
  row.q_WB = QuaternionWxyz(state.R_WB);
  row.u = act.u_applied;
  row.motor_thrusts_N = act.motor_thrusts_N;
  row.motor_commands_N = motor_commands_N;
  row.tilt_rad = TiltAngle(state.R_WB);
  row.saturated = act.saturated;
  return row;
}

/// Hands the row to the options' sink, or keeps it in the result.
inline void RecordLogRow(const LogRow& row, const SimulationOptions& opt, SimulationResult* result) {
  if (opt.log_sink != nullptr) {
    opt.log_sink->Add(row);
  } else {
    result->log.push_back(row);
  }
}

/// Why the run has diverged at this step, or nullptr. The tilt is tested
/// through its cosine, to keep acos out of the loop.
[[gnu::always_inline]] inline const char* DivergenceReason(const DivergenceLimits& limits, double cos_max_tilt,
                                                           bool attitude_only, double cos_tilt, const Vec3d& e_p_W,
                                                           const Vec3d& w_WB_B) {
  if (!attitude_only) {
    if (cos_tilt < cos_max_tilt) return "tilt past the limit";
    if (e_p_W.norm() > limits.max_position_error_m) return "position error past the limit";
  }
  if (w_WB_B.norm() > limits.max_angular_rate_radps) return "angular rate past the limit";
  return nullptr;
}

inline void MarkDiverged(double t, const char* why, SimulationResult* result) {
  result->diverged = true;
  result->diverged_at_s = t;
  result->divergence_reason = why;
}

/// The end of a run: the final state (a non-finite one is a divergence at the
/// planned end) and the metrics.
inline void FinishRun(const Scenario& sc, const PlantVector& x, const MetricsAccumulator& metrics,
                      SimulationResult* result) {
  result->final_state = Unpack(x);
  if (!result->diverged && (!result->final_state.R_WB.allFinite() || !result->final_state.p_WB.allFinite())) {
    MarkDiverged(sc.duration_s, "non-finite state", result);
  }
  result->metrics = metrics.Finish();
}

/// The closed loop of SimulateClosedLoop; `avx2` picks the AVX2 build of the RK4 steps.
/// Inlined into both builds of the loop below.
template <class FlightController>
[[gnu::always_inline]] inline SimulationResult RunClosedLoop(const Scenario& sc, const FlightController& fc,
                                                             const SimulationOptions& opt,
                                                             typename FlightController::Memory* memory,
                                                             [[maybe_unused]] bool avx2) {
  namespace odeint = boost::numeric::odeint;
  const LoopSchedule schedule = MakeLoopSchedule(sc, opt);
  const double dt = schedule.dt_s;
  const bool attitude_only = sc.trajectory.attitude_only();
  const Disturbances disturbances(sc.disturbances, sc.duration_s);
  TruePlant true_plant = MakeTruePlant(sc.vehicle);
  const Motors motors = MakeMotors(sc.vehicle, dt);
  ActuatorMemory actuator_memory;
  // p_d between outer steps, for the metrics (one sincos per outer period on periodic references).
  InnerRatePositions inner_positions(sc.trajectory, dt, schedule.outer_every);
  MetricsAccumulator metrics(dt, sc.duration_s, sc.metrics, opt.error_distribution_metrics);
  SimulationResult result;
  result.planned_duration_s = sc.duration_s;
  if (schedule.log_every > 0 && opt.log_sink == nullptr) {
    result.log.reserve(static_cast<std::size_t>(schedule.n_steps / schedule.log_every + 2));
  }

  PlantVector x = Pack(sc.initial_state);
  PlantInput<double> input;
  odeint::runge_kutta4<PlantVector, double, PlantVector, double, FixedArrayAlgebra, SkipZeroOperations> rk4;
  auto dopri = odeint::make_controlled(sc.dopri5_abs_tol, sc.dopri5_rel_tol, odeint::runge_kutta_dopri5<PlantVector>());
  const DisturbedRhs system{true_plant.plant, input, disturbances, disturbances.no_force() && disturbances.no_torque()};
  const PlantIntegrator<decltype(rk4), decltype(dopri)> integrator{rk4,
                                                                   dopri,
                                                                   sc,
                                                                   system,
                                                                   motors.actuators,
                                                                   sc.vehicle.motor_dynamics.time_constant_s > 0.0,
                                                                   LaggedSubsteps(sc, dt)};
  const double cos_max_tilt = std::cos(sc.divergence.max_tilt_rad);

  // p_d at every step; the rest of the reference is set (and read) at outer steps only.
  FlatReference ref;
  // Steps since the last outer step (k % outer_every, counted instead of divided).
  int since_outer = 0;
  for (long k = 0; k < schedule.n_steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    ApplyModelSteps(disturbances.model_steps(), sc.vehicle, t, &true_plant);
    const RigidBodyState state = Unpack(x);
    if (!IsFinite(state)) {
      MarkDiverged(t, "non-finite state", &result);
      break;
    }
    const bool outer_step = since_outer == 0;
    if (!attitude_only) UpdateReference(sc.trajectory, &inner_positions, k, t, outer_step, &ref);
    const CascadeCommand cmd = ControllerStep(fc, sc.trajectory, attitude_only, t, state, ref, outer_step, memory);
    const bool log_row = schedule.log_every > 0 && k % schedule.log_every == 0;
    const ActuatorOutput act = motors.Apply(cmd.u, log_row, &actuator_memory);
    input.thrust_N = act.u_applied[0];
    input.moment_B_Nm = act.u_applied.tail<3>();

    const double cos_tilt = state.R_WB(2, 2);  // e3 . R_WB e3
    const Vec3d e_p = attitude_only ? Vec3d::Zero() : Vec3d(ref.p_WD - state.p_WB);
    metrics.Add(t, e_p, cmd.e_R, act.u_applied, act.saturated, cos_tilt);
    if (log_row) {
      const Vec4d commanded_N =
          motors.actuated ? motors.actuators.CommandedThrusts(actuator_memory) : act.motor_thrusts_N;
      RecordLogRow(MakeLogRow(t, state, ref.p_WD, e_p, cmd, act, commanded_N), opt, &result);
    }
    if (const char* why = DivergenceReason(sc.divergence, cos_max_tilt, attitude_only, cos_tilt, e_p, state.w_WB_B)) {
      MarkDiverged(t, why, &result);
      break;
    }

    integrator.Advance(x, t, dt, actuator_memory, input, avx2);
    // RK4 leaves R off SO(3) by ~1e-16 per step; one Newton polar step per
    // outer period removes it (Simulator.RotationStaysOnSO3AndDriftsWithoutReprojection
    // in tests/core/simulator_test.cc shows the drift with and without it).
    if (++since_outer == schedule.outer_every) since_outer = 0;
    if (opt.reorthonormalise && since_outer == 0) ReorthonormaliseFlat(x);
  }
  FinishRun(sc, x, metrics, &result);
  return result;
}

#if QUADSMC_HAS_AVX2_CLONES
/// The whole loop built for AVX2 and flattened: the plant step, the cascade's
/// inner step and the loop body in one function, the state in registers
/// across them, no dispatch inside. The same bits (quadsmc/core/cpu_dispatch.h).
template <class FlightController>
QUADSMC_AVX2_CLONE SimulationResult RunClosedLoopAvx2(const Scenario& sc, const FlightController& fc,
                                                      const SimulationOptions& opt,
                                                      typename FlightController::Memory* memory_io) {
  return RunClosedLoop(sc, fc, opt, memory_io, true);
}
#endif

}  // namespace closed_loop_detail

/// Runs scenario `sc` (validated by the caller) with flight controller `fc`,
/// starting from the controller memory `*memory` and leaving the memory of the
/// end of the run there (what a controller accumulates, such as estimator
/// diagnostics or recorded sensor data, is read from it afterwards).
template <class FlightController>
SimulationResult SimulateClosedLoop(const Scenario& sc, const FlightController& fc, const SimulationOptions& opt,
                                    typename FlightController::Memory* memory_io) {
#if QUADSMC_HAS_AVX2_CLONES
  if (UseAvx2()) return closed_loop_detail::RunClosedLoopAvx2(sc, fc, opt, memory_io);
#endif
  return closed_loop_detail::RunClosedLoop(sc, fc, opt, memory_io, false);
}

/// Runs scenario `sc` (validated by the caller) with flight controller `fc`
/// from a default-constructed controller memory.
template <class FlightController>
SimulationResult SimulateClosedLoop(const Scenario& sc, const FlightController& fc, const SimulationOptions& opt) {
  typename FlightController::Memory memory{};
  return SimulateClosedLoop(sc, fc, opt, &memory);
}

}  // namespace quadsmc
