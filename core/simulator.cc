#include "core/simulator.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <boost/numeric/odeint/integrate/integrate_adaptive.hpp>

#include "core/desired_attitude.h"

namespace quadsmc {
namespace odeint = boost::numeric::odeint;

NominalModel NominalModelOf(const VehicleParams& v) {
  return NominalModel{v.mass_kg, v.inertia_B_kgm2, v.drag_Ns_per_m, v.gravity_mps2};
}

std::string ValidateScenario(const Scenario& s) {
  const std::string veh = ValidateVehicle(s.vehicle);
  if (!veh.empty()) return "vehicle." + veh;
  if (!(s.duration_s > 0.0) || !std::isfinite(s.duration_s)) return "duration_s: must be finite and > 0";
  if (!(s.rates.inner_hz > 0.0) || !(s.rates.outer_hz > 0.0)) return "rates: must be > 0";
  if (s.rates.outer_hz > s.rates.inner_hz) return "rates.outer_hz: must not exceed inner_hz";
  const double ratio = s.rates.inner_hz / s.rates.outer_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9) return "rates.outer_hz: inner_hz / outer_hz must be an integer";
  if (s.rates.substeps < 1) return "rates.substeps: must be >= 1";
  if (!IsRotation(s.initial_state.R_WB, 1e-6)) return "initial_state: attitude is not a rotation";
  if (s.trajectory.attitude_only() && !s.allow_improper_reference) {
    for (double t = 0.0; t <= s.duration_s; t += 0.25) {
      const Mat3d R = s.trajectory.EvaluateAttitude(t).R_WD;
      if (!IsRotation(R, 1e-9)) {
        std::ostringstream os;
        os << "trajectory: reference R_d at t = " << t << " s is not a rotation (det = " << R.determinant()
           << "); the printed eq. (35) is a reflection (ERRATA E3): set allow_improper_reference: true to reproduce "
              "the paper's Table 3 with it";
        return os.str();
      }
    }
  }
  const auto check_gain = [](const Vec3d& g, const char* name) -> std::string {
    if (!g.allFinite() || (g.array() <= 0.0).any()) return std::string("gains.") + name + ": every entry must be > 0";
    return "";
  };
  std::string e;
  if (const auto* smc = std::get_if<SmcGains>(&s.gains)) {
    for (const auto& [g, n] : {std::pair{smc->outer.c, "outer.c"}, {smc->outer.k, "outer.k"},
                               {smc->outer.eta, "outer.eta"}, {smc->outer.phi, "outer.phi"},
                               {smc->inner.beta, "inner.beta"}, {smc->inner.lambda, "inner.lambda"},
                               {smc->inner.gamma, "inner.gamma"}, {smc->inner.phi, "inner.phi"}}) {
      if (!(e = check_gain(g, n)).empty()) return e;
    }
    if (!(smc->inner.epsilon > 0.0)) return "gains.inner.epsilon: must be > 0";
  } else {
    const auto& pd = std::get<PdGains>(s.gains);
    for (const auto& [g, n] : {std::pair{pd.kp, "outer.kp"}, {pd.kd, "outer.kd"}, {pd.kR, "inner.kR"},
                               {pd.kw, "inner.kw"}}) {
      if (!(e = check_gain(g, n)).empty()) return e;
    }
  }
  return "";
}

namespace {

Eigen::Vector4d QuaternionWxyz(const Mat3d& R) {
  const Eigen::Quaterniond q(R);
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

void ReorthonormaliseFlat(PlantVector& x) {
  Mat3d R;
  R << x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13], x[14];
  R = ReorthonormaliseStep(R);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) x[6 + 3 * r + c] = R(r, c);
  }
}

template <typename Controller>
SimulationResult RunLoop(const Scenario& sc, const Controller& controller, const SimulationOptions& opt) {
  const double dt = 1.0 / sc.rates.inner_hz;
  const int outer_every = static_cast<int>(std::lround(sc.rates.inner_hz / sc.rates.outer_hz));
  const long n_steps = std::lround(sc.duration_s * sc.rates.inner_hz);
  const bool attitude_only = sc.trajectory.attitude_only();
  const VehicleParams& veh = sc.vehicle;
  const MotorMixer mixer(veh.arm_length_m, veh.yaw_moment_per_thrust_m);
  const Disturbances disturbances(sc.disturbances, sc.duration_s);
  const RateDifferentiator differentiator(1.0 / sc.rates.outer_hz, sc.rate_filter_time_constant_s);
  RateDifferentiatorState diff_state;

  double mass = veh.mass_kg;
  Mat3d inertia = veh.inertia_B_kgm2;
  QuadrotorPlant plant(MakePlantParams(mass, inertia, veh.drag_Ns_per_m, veh.gravity_mps2));
  std::size_t next_model_step = 0;

  MetricsAccumulator metrics(dt, sc.duration_s, sc.metrics);
  SimulationResult result;
  result.planned_duration_s = sc.duration_s;
  const long log_every = opt.record_log ? std::max(1L, std::lround(sc.rates.inner_hz / opt.log_rate_hz)) : 0;
  if (opt.record_log) result.log.reserve(static_cast<std::size_t>(n_steps / log_every + 2));

  PlantVector x = Pack(sc.initial_state);
  PlantInput<double> input;
  Vec3d force_W = Vec3d::Zero();
  AttitudeReference att_held;
  Vec3d s_outer = Vec3d::Zero();
  double t_outer = 0.0;

  odeint::runge_kutta4<PlantVector> rk4;
  auto dopri = odeint::make_controlled(sc.dopri5_abs_tol, sc.dopri5_rel_tol, odeint::runge_kutta_dopri5<PlantVector>());
  const auto system = [&](const PlantVector& xs, PlantVector& dxdt, double t) {
    PlantInput<double> u = input;
    u.force_ext_W_N = disturbances.ForceW(t);
    u.torque_ext_B_Nm = disturbances.TorqueB(t);
    plant.Derivatives(xs, u, dxdt);
  };

  const auto diverge = [&](double t, const char* why) {
    result.diverged = true;
    result.diverged_at_s = t;
    result.divergence_reason = why;
  };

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
      plant = QuadrotorPlant(MakePlantParams(mass, inertia, veh.drag_Ns_per_m, veh.gravity_mps2));
    }

    const RigidBodyState state = Unpack(x);
    if (!std::isfinite(state.p_WB.sum() + state.v_WB_W.sum() + state.R_WB.sum() + state.w_WB_B.sum())) {
      diverge(t, "non-finite state");
      break;
    }
    const FlatReference ref = attitude_only ? FlatReference{} : sc.trajectory.Evaluate(t);

    if (k % outer_every == 0) {
      t_outer = t;
      if (attitude_only) {
        att_held = sc.trajectory.EvaluateAttitude(t);
        force_W.setZero();
        s_outer.setZero();
      } else {
        const OuterLoopOutput out = controller.ComputeOuter(state, ref);
        force_W = out.force_W_N;
        s_outer = out.s;
        if (sc.rate_source == AttitudeRateSource::kNumerical) {
          if (k == 0) differentiator.Initialize(out.attitude, &diff_state);
          att_held = differentiator.Update(out.attitude.R_WD, &diff_state);
        } else {
          att_held = out.attitude;
        }
      }
    }
    AttitudeReference att = att_held;
    if (sc.propagate_attitude_reference && k % outer_every != 0) {
      const double tau = t - t_outer;
      att.R_WD = att_held.R_WD * ExpSO3<double>(att_held.w_WD_D * tau + 0.5 * att_held.dw_WD_D * tau * tau);
      att.w_WD_D = att_held.w_WD_D + att_held.dw_WD_D * tau;
    }

    const InnerLoopOutput inner = controller.ComputeInner(state, att);
    const Vec4d u_cmd(ThrustAlongBodyZ(force_W, state.R_WB), inner.moment_B_Nm.x(), inner.moment_B_Nm.y(),
                      inner.moment_B_Nm.z());
    const ActuatorOutput act = ApplyMotorLimits(mixer, veh, u_cmd);
    input.thrust_N = act.u_applied[0];
    input.moment_B_Nm = act.u_applied.tail<3>();

    const double tilt = TiltAngle(state.R_WB);
    const Vec3d e_p = attitude_only ? Vec3d::Zero() : Vec3d(ref.p_W - state.p_WB);
    metrics.Add(t, e_p, inner.e_R, act.u_applied, act.saturated, tilt);

    if (log_every > 0 && k % log_every == 0) {
      LogRow row;
      row.t = t;
      row.p_WB = state.p_WB;
      row.p_d = ref.p_W;
      row.v_WB_W = state.v_WB_W;
      row.e_p = e_p;
      row.e_R = inner.e_R;
      row.e_w = inner.e_w;
      row.s_outer = s_outer;
      row.s_inner = inner.s;
      row.q_WB = QuaternionWxyz(state.R_WB);
      row.u = act.u_applied;
      row.motor_thrusts_N = act.motor_thrusts_N;
      row.tilt_rad = tilt;
      row.saturated = act.saturated;
      result.log.push_back(row);
    }

    if (!attitude_only) {
      if (tilt > sc.divergence.max_tilt_rad) {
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

    if (sc.integrator == IntegratorKind::kRk4) {
      const double h = dt / sc.rates.substeps;
      for (int j = 0; j < sc.rates.substeps; ++j) rk4.do_step(system, x, t + j * h, h);
    } else {
      odeint::integrate_adaptive(dopri, system, x, t, t + dt, dt);
    }
    // One Newton polar step per step keeps R on SO(3) to round-off.
    ReorthonormaliseFlat(x);
  }
  if (!result.diverged) {
    const RigidBodyState final_state = Unpack(x);
    if (!final_state.R_WB.allFinite() || !final_state.p_WB.allFinite()) diverge(sc.duration_s, "non-finite state");
  }
  result.metrics = metrics.Finish();
  result.final_state = Unpack(x);
  return result;
}

}  // namespace

SimulationResult Simulate(const Scenario& scenario, const SimulationOptions& options) {
  const std::string problem = ValidateScenario(scenario);
  if (!problem.empty()) throw std::invalid_argument(problem);
  const NominalModel model = NominalModelOf(scenario.vehicle);
  if (const auto* smc = std::get_if<SmcGains>(&scenario.gains)) {
    return RunLoop(scenario, SmcController(*smc, model), options);
  }
  return RunLoop(scenario, PdController(std::get<PdGains>(scenario.gains), model), options);
}

}  // namespace quadsmc
