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

#include <cmath>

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

/// The closed loop of SimulateClosedLoop; `avx2` picks the AVX2 build of the RK4 steps.
/// Inlined into both builds of the loop below.
template <class FlightController>
[[gnu::always_inline]] inline SimulationResult RunClosedLoop(const Scenario& sc, const FlightController& fc,
                                                             const SimulationOptions& opt,
                                                             typename FlightController::Memory* memory_io,
                                                             [[maybe_unused]] bool avx2) {
  namespace odeint = boost::numeric::odeint;
  const double dt = 1.0 / sc.rates.inner_hz;
  const int outer_every = static_cast<int>(std::lround(sc.rates.inner_hz / sc.rates.outer_hz));
  const long n_steps = std::lround(sc.duration_s * sc.rates.inner_hz);
  const bool attitude_only = sc.trajectory.attitude_only();
  const VehicleParams& veh = sc.vehicle;
  const MotorMixer mixer(veh.arm_length_m, veh.yaw_moment_per_thrust_m);
  const Disturbances disturbances(sc.disturbances, sc.duration_s);
  typename FlightController::Memory& memory = *memory_io;

  double mass = veh.mass_kg;
  Mat3d inertia = veh.inertia_B_kgm2;
  QuadrotorPlant plant(MakePlantParams(mass, inertia, veh.drag_Ns_per_m, veh.gravity_mps2, veh.rotor_drag_B_Ns_per_m));
  std::size_t next_model_step = 0;

  // p_d between outer steps, for the metrics (one sincos per outer period on periodic references).
  InnerRatePositions inner_positions(sc.trajectory, dt, outer_every);
  MetricsAccumulator metrics(dt, sc.duration_s, sc.metrics, opt.error_distribution_metrics);
  SimulationResult result;
  result.planned_duration_s = sc.duration_s;
  const long log_every = opt.record_log ? std::max(1L, std::lround(sc.rates.inner_hz / opt.log_rate_hz)) : 0;
  if (opt.record_log && opt.log_sink == nullptr) result.log.reserve(static_cast<std::size_t>(n_steps / log_every + 2));

  PlantVector x = Pack(sc.initial_state);
  PlantInput<double> input;

  odeint::runge_kutta4<PlantVector, double, PlantVector, double, FixedArrayAlgebra, SkipZeroOperations> rk4;
  auto dopri = odeint::make_controlled(sc.dopri5_abs_tol, sc.dopri5_rel_tol, odeint::runge_kutta_dopri5<PlantVector>());
  const bool no_disturbance = disturbances.no_force() && disturbances.no_torque();
  const double cos_max_tilt = std::cos(sc.divergence.max_tilt_rad);
  // The general right-hand side (disturbances evaluated at each stage time);
  // the adaptive Dormand-Prince path and disturbed RK4 runs use it.
  const auto system = [&](const PlantVector& xs, PlantVector& dxdt, double t) {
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
  };
  // Undisturbed RK4 steps, the common case: the right-hand side is chosen once
  // per plant step (not once per stage), and each variant is a stateless
  // functor the stepper inlines. Same arithmetic as `system`, bit for bit.
  // The plant step is most of a run's instructions: on a CPU with AVX2 it
  // takes the AVX2 build, with the same result (quadsmc/core/cpu_dispatch.h).
  const auto rk4_steps = [&](auto rhs, double t, double h) {
#if QUADSMC_HAS_AVX2_CLONES
    if (avx2) {
      closed_loop_detail::Rk4StepsAvx2(rk4, rhs, x, t, h, sc.rates.substeps);
      return;
    }
#endif
    closed_loop_detail::Rk4Steps(rk4, rhs, x, t, h, sc.rates.substeps);
  };
  const auto step_rk4 = [&](double t) {
    const double h = dt / sc.rates.substeps;
    if (!no_disturbance) {
      rk4_steps(system, t, h);
    } else if (plant.diagonal_inertia()) {
      rk4_steps(closed_loop_detail::UndisturbedRhs<true>{plant, input}, t, h);
    } else {
      rk4_steps(closed_loop_detail::UndisturbedRhs<false>{plant, input}, t, h);
    }
  };

  // Motor lag and computation delay (quadsmc/core/actuator_dynamics.h); when
  // the vehicle has none, the ideal path below is the only one taken.
  const bool actuated = HasActuatorDynamics(veh);
  const ActuatorModel actuators(veh, dt);
  ActuatorMemory actuator_memory;
  double t_period = 0.0;
  const auto system_lagged = [&](const PlantVector& xs, PlantVector& dxdt, double t) {
    const Vec4d u = actuators.InputsAt(actuator_memory, t - t_period);
    input.thrust_N = u[0];
    input.moment_B_Nm = u.tail<3>();
    system(xs, dxdt, t);
  };
  const bool lagged = veh.motor_dynamics.time_constant_s > 0.0;
  // RK4 samples the thrust at three points of each step; a lag faster than the
  // step would be seen at the wrong weight, so such steps are split until
  // each is at most tau / 2 (docs/simulation.md, "Motor dynamics").
  const int lagged_substeps =
      lagged ? std::max(sc.rates.substeps,
                        static_cast<int>(std::ceil(2.0 * dt / veh.motor_dynamics.time_constant_s - 1e-9)))
             : sc.rates.substeps;

  const auto diverge = [&](double t, const char* why) {
    result.diverged = true;
    result.diverged_at_s = t;
    result.divergence_reason = why;
  };

  // p_d at every step; the rest of the reference is set (and read) at outer steps only.
  FlatReference ref;
  // Steps since the last outer step (k % outer_every, counted instead of divided).
  int since_outer = 0;
  long k = 0;
  for (; k < n_steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    // Model changes (the controller keeps its nominal model).
    while (next_model_step < disturbances.model_steps().size() &&
           disturbances.model_steps()[next_model_step].t_s <= t + 1e-12) {
      const ModelStep& ms = disturbances.model_steps()[next_model_step++];
      if (ms.kind == ModelStep::Kind::kMass) {
        mass += ms.mass_delta_kg;
      } else {
        inertia *= 1.0 + ms.inertia_delta_fraction;
      }
      plant = QuadrotorPlant(
          MakePlantParams(mass, inertia, veh.drag_Ns_per_m, veh.gravity_mps2, veh.rotor_drag_B_Ns_per_m));
    }

    const RigidBodyState state = Unpack(x);
    if (!std::isfinite(state.p_WB.sum() + state.v_WB_W.sum() + state.R_WB.sum() + state.w_WB_B.sum())) {
      diverge(t, "non-finite state");
      break;
    }
    const bool outer_step = since_outer == 0;
    // The full reference (with derivatives) only where the position loop runs.
    if (!attitude_only) {
      if (outer_step) {
        ref = sc.trajectory.Evaluate(t);
      } else {
        ref.p_WD = inner_positions.At(k);
      }
    }

    if (outer_step) {
      if (attitude_only) {
        fc.AttitudeOnlyStep(t, sc.trajectory.EvaluateAttitude(t), &memory);
      } else {
        fc.OuterStep(t, state, ref, &memory);
      }
    }
    const CascadeCommand cmd = fc.InnerStep(t, state, &memory);
    const Vec4d& u_cmd = cmd.u;
    const bool log_row = log_every > 0 && k % log_every == 0;
    // Without limits the mixer's per-motor thrusts are read only by the log: a step
    // that writes no row passes the command through (the same u_applied, unsaturated).
    const ActuatorOutput act = actuated                                ? actuators.Step(u_cmd, &actuator_memory)
                               : (veh.motor_limits_enabled || log_row) ? ApplyMotorLimits(mixer, veh, u_cmd)
                                                                       : ActuatorOutput{u_cmd, Vec4d::Zero(), false};
    input.thrust_N = act.u_applied[0];
    input.moment_B_Nm = act.u_applied.tail<3>();

    // Tilt through its cosine, e3 . R_WB e3, to keep acos out of the loop.
    const double cos_tilt = state.R_WB(2, 2);
    const Vec3d e_p = attitude_only ? Vec3d::Zero() : Vec3d(ref.p_WD - state.p_WB);
    metrics.Add(t, e_p, cmd.e_R, act.u_applied, act.saturated, cos_tilt);

    if (log_row) {
      LogRow row;
      row.t_s = t;
      row.p_WB = state.p_WB;
      row.p_WD = ref.p_WD;
      row.v_WB_W = state.v_WB_W;
      row.e_p_W = e_p;
      row.e_R_B = cmd.e_R;
      row.e_w_B = cmd.e_w;
      row.smc_s_outer_mps = cmd.smc_s_outer_mps;
      row.smc_s_inner_radps = cmd.smc_s_inner_radps;
      row.q_WB = QuaternionWxyz(state.R_WB);
      row.u = act.u_applied;
      row.motor_thrusts_N = act.motor_thrusts_N;
      row.motor_commands_N = actuated ? actuators.CommandedThrusts(actuator_memory) : act.motor_thrusts_N;
      row.tilt_rad = TiltAngle(state.R_WB);
      row.saturated = act.saturated;
      if (opt.log_sink != nullptr) {
        opt.log_sink->Add(row);
      } else {
        result.log.push_back(row);
      }
    }

    if (!attitude_only) {
      if (cos_tilt < cos_max_tilt) {
        diverge(t, "tilt past the limit");
        break;
      }
      if (e_p.norm() > sc.divergence.max_position_error_m) {
        diverge(t, "position error past the limit");
        break;
      }
    }
    if (state.w_WB_B.norm() > sc.divergence.max_angular_rate_radps) {
      diverge(t, "angular rate past the limit");
      break;
    }

    if (lagged) {
      t_period = t;
      if (sc.integrator == IntegratorKind::kRk4) {
        const double h = dt / lagged_substeps;
        for (int j = 0; j < lagged_substeps; ++j) rk4.do_step(system_lagged, x, t + j * h, h);
      } else {
        odeint::integrate_adaptive(dopri, system_lagged, x, t, t + dt, dt);
      }
    } else if (sc.integrator == IntegratorKind::kRk4) {
      step_rk4(t);
    } else {
      odeint::integrate_adaptive(dopri, system, x, t, t + dt, dt);
    }
    // RK4 leaves R off SO(3) by ~1e-16 per step; one Newton polar step per
    // outer period removes it (tests/core/closed_loop_test.cc shows the drift
    // with and without it).
    if (++since_outer == outer_every) since_outer = 0;
    if (opt.reorthonormalise && since_outer == 0) ReorthonormaliseFlat(x);
  }
  if (!result.diverged) {
    const RigidBodyState final_state = Unpack(x);
    if (!final_state.R_WB.allFinite() || !final_state.p_WB.allFinite()) diverge(sc.duration_s, "non-finite state");
  }
  result.metrics = metrics.Finish();
  result.final_state = Unpack(x);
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
