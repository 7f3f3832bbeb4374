#include "quadsmc/core/batch/batch_simulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "quadsmc/core/actuator_dynamics.h"
#include "quadsmc/core/batch/batch_lanes.h"
#include "quadsmc/core/desired_attitude.h"

namespace quadsmc {
namespace batch_detail {

// Every field of these structs is either read by the batch or rejected by
// BatchUnsupportedReason. A new field changes the size and stops the build
// here, so that a future feature cannot slip through a batch unsimulated:
// teach the kernel the field, or reject non-default values of it.
#if defined(__x86_64__) && defined(__GLIBCXX__)
static_assert(sizeof(VehicleParams) == 256, "VehicleParams changed: update BatchUnsupportedReason and the kernel");
// (1608: the UWB tag anisotropy of estimated runs, which the batch rejects as a whole.)
static_assert(sizeof(Scenario) == 1608, "Scenario changed: update BatchUnsupportedReason and the kernel");
static_assert(sizeof(DisturbanceSpec) == 96, "DisturbanceSpec changed: update the batch");
static_assert(sizeof(LoopRates) == 24, "LoopRates changed: update the batch");
static_assert(sizeof(SmcGains) == 216, "SmcGains changed: update the batch");
static_assert(sizeof(PdGains) == 112, "PdGains changed: update the batch");
static_assert(sizeof(PidGains) == 208, "PidGains changed: update the batch");
#endif

struct ChunkContext {
  std::size_t lanes{0};
  std::array<const Scenario*, kMaxLanes> scenario{};
  std::vector<Disturbances> disturbances;
  std::vector<SimulationResult> results;
  std::array<bool, kMaxLanes> external{};
  std::array<bool, kMaxLanes> analytic{};  ///< the kernel evaluates the lane's reference
  std::array<std::size_t, kMaxLanes> next_model_step{};
  std::array<double, kMaxLanes> mass_kg{};
  std::array<Mat3d, kMaxLanes> inertia{};
  std::size_t model_steps_left{0};    ///< over all lanes; 0 skips the per-step scan
  std::vector<LaneArray> delay_ring;  ///< ChunkParams::delay_slots x 4 delayed commands
};

LaneArray* DelayRing(ChunkContext* ctx) { return ctx->delay_ring.data(); }

namespace {

RigidBodyState LaneStateOf(const LaneArray x[18], std::size_t l) {
  PlantVector v;
  for (int i = 0; i < 18; ++i) v[i] = x[i].v[l];
  return Unpack(v);
}

void SetPlantLane(const Scenario& sc, double mass_kg, const Mat3d& inertia, std::size_t l, PlantLanes* plant) {
  const VehicleParams& veh = sc.vehicle;
  const PlantParams pp =
      MakePlantParams(mass_kg, inertia, veh.drag_Ns_per_m, veh.gravity_mps2, veh.rotor_drag_B_Ns_per_m);
  plant->inv_mass.v[l] = 1.0 / pp.mass_kg;  // as QuadrotorPlant caches it
  plant->gravity_mps2.v[l] = pp.gravity_mps2;
  for (int i = 0; i < 3; ++i) plant->drag[i].v[l] = pp.drag_Ns_per_m[i];
  for (int i = 0; i < 3; ++i) plant->rotor_drag[i].v[l] = pp.rotor_drag_B_Ns_per_m[i];
  plant->any_rotor_drag = plant->any_rotor_drag || !pp.rotor_drag_B_Ns_per_m.isZero(0.0);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      plant->inertia[3 * r + c].v[l] = pp.inertia_B_kgm2(r, c);
      plant->inertia_inv[3 * r + c].v[l] = pp.inertia_inv_B(r, c);
      if (r != c && (pp.inertia_B_kgm2(r, c) != 0.0 || pp.inertia_inv_B(r, c) != 0.0)) plant->any_full_inertia = true;
    }
  }
}

// The feedforward attitude of `ref` into lane l of `out`.
void SetFeedforward(const Scenario& sc, const FlatReference& ref, std::size_t l, ReferenceLanes* out) {
  const NominalModel model = NominalModelOf(sc.vehicle);
  const AttitudeReference ff = FeedforwardAttitude(ref, model.gravity_mps2, Vec3d(model.drag_Ns_per_m / model.mass_kg),
                                                   ThrustBoundOf(sc.gains), model.mass_kg);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out->ff_R[3 * r + c].v[l] = ff.R_WD(r, c);
    out->ff_w[r].v[l] = ff.w_WD_D[r];
    out->ff_dw[r].v[l] = ff.dw_WD_D[r];
  }
}

}  // namespace

void EvaluateReferences(ChunkContext* ctx, double t, bool outer, bool first_outer, const LaneArray& active,
                        ReferenceLanes* out) {
  for (std::size_t l = 0; l < ctx->lanes; ++l) {
    if (active.v[l] == 0.0) continue;
    const Scenario& sc = *ctx->scenario[l];
    if (sc.trajectory.attitude_only()) {
      if (!outer) continue;
      const AttitudeReference a = sc.trajectory.EvaluateAttitude(t);
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) out->att_R[3 * r + c].v[l] = a.R_WD(r, c);
        out->att_w[r].v[l] = a.w_WD_D[r];
        out->att_dw[r].v[l] = a.dw_WD_D[r];
      }
      out->cos_yaw.v[l] = 1.0;
      out->sin_yaw.v[l] = 0.0;
      continue;
    }
    if (ctx->analytic[l]) {
      // The kernel evaluated this lane's reference (at inner steps too, whatever the other
      // lanes are); only the feedforward attitude is left.
      if (!outer || !(first_outer || sc.rate_source == AttitudeRateSource::kFeedforward)) continue;
      FlatReference ref;
      for (int i = 0; i < 3; ++i) {
        ref.p_WD[i] = out->p[i].v[l];
        ref.v_WD_W[i] = out->v[i].v[l];
        ref.a_WD_W[i] = out->a[i].v[l];
        ref.j_WD_W[i] = out->j[i].v[l];
        ref.s_WD_W[i] = out->s[i].v[l];
      }
      ref.yaw_rad = out->yaw.v[l];
      ref.yaw_rate_radps = out->yaw_rate.v[l];
      ref.yaw_acc_radps2 = out->yaw_acc.v[l];
      SetFeedforward(sc, ref, l, out);
      continue;
    }
    if (!outer) {
      const Vec3d p = sc.trajectory.EvaluatePosition(t);
      for (int i = 0; i < 3; ++i) out->p[i].v[l] = p[i];
      continue;
    }
    const FlatReference ref = sc.trajectory.Evaluate(t);
    for (int i = 0; i < 3; ++i) {
      out->p[i].v[l] = ref.p_WD[i];
      out->v[i].v[l] = ref.v_WD_W[i];
      out->a[i].v[l] = ref.a_WD_W[i];
    }
    out->cos_yaw.v[l] = std::cos(ref.yaw_rad);
    out->sin_yaw.v[l] = std::sin(ref.yaw_rad);
    // The cascade reads the feedforward rates to seed the differentiator, or
    // at every step when they are the rate source.
    if (first_outer || sc.rate_source == AttitudeRateSource::kFeedforward) SetFeedforward(sc, ref, l, out);
  }
}

void EvaluateExternal(ChunkContext* ctx, double t, LaneArray force_W[3], LaneArray torque_B[3]) {
  for (std::size_t l = 0; l < ctx->lanes; ++l) {
    if (!ctx->external[l]) continue;
    const Vec3d f = ctx->disturbances[l].ForceW(t);
    const Vec3d tau = ctx->disturbances[l].TorqueB(t);
    for (int i = 0; i < 3; ++i) {
      force_W[i].v[l] = f[i];
      torque_B[i].v[l] = tau[i];
    }
  }
}

void ApplyModelSteps(ChunkContext* ctx, double t, PlantLanes* plant) {
  if (t >= 0.0 && ctx->model_steps_left == 0) return;
  for (std::size_t l = 0; l < ctx->lanes; ++l) {
    const Scenario& sc = *ctx->scenario[l];
    if (t < 0.0) {
      ctx->mass_kg[l] = sc.vehicle.mass_kg;
      ctx->inertia[l] = sc.vehicle.inertia_B_kgm2;
      SetPlantLane(sc, ctx->mass_kg[l], ctx->inertia[l], l, plant);
      continue;
    }
    const auto& steps = ctx->disturbances[l].model_steps();
    if (ctx->next_model_step[l] >= steps.size()) continue;
    bool changed = false;
    // Same rule as the scalar loop: a step at t_s applies from the first control step t >= t_s.
    while (ctx->next_model_step[l] < steps.size() && steps[ctx->next_model_step[l]].t_s <= t + 1e-12) {
      const ModelStep& ms = steps[ctx->next_model_step[l]++];
      --ctx->model_steps_left;
      if (ms.kind == ModelStep::Kind::kMass) {
        ctx->mass_kg[l] += ms.mass_delta_kg;
      } else {
        ctx->inertia[l] *= 1.0 + ms.inertia_delta_fraction;
      }
      changed = true;
    }
    if (changed) SetPlantLane(sc, ctx->mass_kg[l], ctx->inertia[l], l, plant);
  }
}

void LogSO3Lanes(const LaneArray R[9], std::size_t lanes, LaneArray out[3]) {
  for (std::size_t l = 0; l < lanes; ++l) {
    Mat3d M;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) M(r, c) = R[3 * r + c].v[l];
    }
    const Vec3d phi = LogSO3(M);
    for (int i = 0; i < 3; ++i) out[i].v[l] = phi[i];
  }
}

namespace {

// MetricsAccumulator::FinishError for lane l of axis i of one error signal.
ErrorIndices FinishError(const MetricLanes& m, bool position, int i, std::size_t l, double dt, double t_end) {
  ErrorIndices x;
  const double n = m.n.v[l], n_late = m.n_late.v[l];
  double sum_sq_late = 0.0, last_violation_t = -1.0, within = 0.0, m2 = 0.0;
  if (position) {
    x.iae = m.p_iae[i].v[l];
    x.ise = m.p_ise[i].v[l];
    x.mae = m.p_mae[i].v[l];
    x.min = m.p_min[i].v[l];
    x.max = m.p_max[i].v[l];
    x.overshoot = m.p_overshoot[i].v[l];
    sum_sq_late = m.p_sum_sq_late[i].v[l];
    last_violation_t = m.p_last_violation_t[i].v[l];
    within = m.p_within[i].v[l];
    m2 = m.p_m2[i].v[l];
  } else {
    x.iae = m.r_iae[i].v[l];
    x.ise = m.r_ise[i].v[l];
    x.mae = m.r_mae[i].v[l];
    x.min = x.max = m.r_first[i].v[l];
    sum_sq_late = m.r_sum_sq_late[i].v[l];
  }
  if (n_late > 0) x.rms_last_half = std::sqrt(sum_sq_late / n_late);
  const double settle = last_violation_t < 0.0 ? 0.0 : last_violation_t + dt;
  if (settle < t_end - 0.5 * dt) x.settling_time_s = settle;
  if (n > 0) {
    x.share_within_band = within / n;
    x.std_dev = std::sqrt(m2 / n);
  }
  return x;
}

// MetricsAccumulator::Finish for lane l.
RunMetrics FinishMetrics(const MetricLanes& m, std::size_t l, double dt) {
  RunMetrics r;
  const double n = m.n.v[l], n_late = m.n_late.v[l];
  const double t_end = n * dt;
  for (int i = 0; i < 3; ++i) {
    r.position[i] = FinishError(m, true, i, l, dt, t_end);
    r.attitude[i] = FinishError(m, false, i, l, dt, t_end);
  }
  for (int j = 0; j < 4; ++j) {
    r.inputs[j].isci = m.isci[j].v[l];
    r.inputs[j].max_abs = m.max_abs[j].v[l];
    r.inputs[j].chattering = m.chattering[j].v[l];
    if (t_end > 0.0) r.inputs[j].chattering /= t_end;
  }
  if (n_late > 0) r.attitude_error_rms_last_half = std::sqrt(m.eR_sq_late.v[l] / n_late);
  r.max_tilt_rad = std::acos(std::clamp(m.min_cos_tilt.v[l], -1.0, 1.0));
  r.motor_saturation_share = n > 0 ? m.n_saturated.v[l] / n : 0.0;
  r.duration_s = t_end;
  return r;
}

}  // namespace

void MarkDiverged(ChunkContext* ctx, std::size_t lane, double t, const char* why, const LaneArray x[18],
                  const MetricLanes& metrics) {
  SimulationResult& r = ctx->results[lane];
  r.diverged = true;
  r.diverged_at_s = t;
  r.divergence_reason = why;
  r.final_state = LaneStateOf(x, lane);
  r.metrics = FinishMetrics(metrics, lane, 1.0 / ctx->scenario[lane]->rates.inner_hz);
}

void Finish(ChunkContext* ctx, const LaneArray x[18], const LaneArray& active, const MetricLanes& metrics) {
  for (std::size_t l = 0; l < ctx->lanes; ++l) {
    SimulationResult& r = ctx->results[l];
    const Scenario& sc = *ctx->scenario[l];
    if (active.v[l] != 0.0) {
      r.final_state = LaneStateOf(x, l);
      if (!r.final_state.R_WB.allFinite() || !r.final_state.p_WB.allFinite()) {
        r.diverged = true;
        r.diverged_at_s = sc.duration_s;
        r.divergence_reason = "non-finite state";
      }
      r.metrics = FinishMetrics(metrics, l, 1.0 / sc.rates.inner_hz);
    }
    r.planned_duration_s = sc.duration_s;
  }
}

namespace {

// RK4 steps per inner period, as the scalar loop takes them: a motor lag faster than half a step
// splits the step until each is at most tau / 2 (docs/simulation.md, "Motor dynamics").
int PlantSubsteps(const Scenario& s) {
  const double tau = s.vehicle.motor_dynamics.time_constant_s;
  if (!(tau > 0.0)) return s.rates.substeps;
  const double dt = 1.0 / s.rates.inner_hz;
  return std::max(s.rates.substeps, static_cast<int>(std::ceil(2.0 * dt / tau - 1e-9)));
}

LawKind LawOf(const Scenario& s) {
  if (std::holds_alternative<PdGains>(s.gains)) return LawKind::kPd;
  if (std::holds_alternative<PidGains>(s.gains)) return LawKind::kPid;
  return LawKind::kSmc;
}

void SetVec(const Vec3d& v, LaneArray* a, std::size_t l) {
  for (int i = 0; i < 3; ++i) a[i].v[l] = v[i];
}

// The kernel evaluates its own sin and cos exactly for phases of magnitude up to
// 2^23 pi/2 (the range of its argument reduction); a lane whose phase could go
// further evaluates its reference lane by lane.
constexpr double kMaxAnalyticPhaseRad = 1e6;

// Helix and vertical circle: the parameters of p0 + lin t + r (cos(w t) u + sin(w t) v).
void SetAnalyticReference(const Scenario& sc, std::size_t l, ChunkParams* p, ChunkContext* ctx) {
  Vec3d p0 = Vec3d::Zero(), lin = Vec3d::Zero(), u = Vec3d::Zero(), v = Vec3d::Zero();
  double radius = 0.0, omega = 0.0, yaw0 = 0.0, yaw_rate = 0.0;
  if (const auto* h = std::get_if<HelixTrajectory>(&sc.trajectory.impl())) {
    p0 = Vec3d(0.0, 0.0, h->z0_m);
    lin = Vec3d(0.0, 0.0, h->climb_mps);
    u = Vec3d::UnitX();
    v = Vec3d::UnitY();
    radius = h->radius_m;
    omega = h->omega_radps;
    yaw_rate = h->yaw_rate_radps;
  } else if (const auto* c = std::get_if<VerticalCircleTrajectory>(&sc.trajectory.impl())) {
    p0 = c->center_W;
    u = Vec3d(std::cos(c->plane_azimuth_rad), std::sin(c->plane_azimuth_rad), 0.0);
    v = Vec3d::UnitZ();
    radius = c->radius_m;
    omega = c->omega_radps;
    yaw0 = c->yaw_rad;
  } else {
    p->any_scalar_reference = true;
    return;
  }
  if (!(std::abs(omega) * sc.duration_s <= kMaxAnalyticPhaseRad) ||
      !(std::abs(yaw_rate) * sc.duration_s <= kMaxAnalyticPhaseRad)) {
    p->any_scalar_reference = true;
    return;
  }
  ctx->analytic[l] = true;
  p->analytic.v[l] = 1.0;
  SetVec(p0, p->ref_p0, l);
  SetVec(lin, p->ref_lin, l);
  SetVec(u, p->ref_u, l);
  SetVec(v, p->ref_v, l);
  p->ref_radius_m.v[l] = radius;
  p->ref_omega_radps.v[l] = omega;
  p->ref_yaw0_rad.v[l] = yaw0;
  p->ref_yaw_rate_radps.v[l] = yaw_rate;
}

// The actuator dynamics of lane l, as ActuatorModel holds them.
void SetActuators(const Scenario& sc, std::size_t l, ChunkParams* p) {
  const VehicleParams& veh = sc.vehicle;
  const MotorDynamics& md = veh.motor_dynamics;
  p->thrust_coefficient.v[l] = 1.0;  // lanes without the rotor-speed model never read it
  if (!HasActuatorDynamics(veh)) return;
  p->any_actuated = true;
  p->actuated.v[l] = 1.0;
  p->delay_periods.v[l] = veh.computation_delay_periods;
  p->delay_slots = std::max(p->delay_slots, veh.computation_delay_periods);
  if (md.time_constant_s > 0.0) {
    const double dt = 1.0 / sc.rates.inner_hz;  // ActuatorModel's control period
    p->any_lagged = true;
    p->lagged.v[l] = 1.0;
    p->lag_decay_per_s.v[l] = 1.0 / md.time_constant_s;
    p->lag_exp_dt.v[l] = std::exp(-dt / md.time_constant_s);
  }
  if (md.thrust_coefficient_N_per_radps2 > 0.0) {
    p->any_rotor_speed = true;
    p->rotor_speed.v[l] = 1.0;
    p->thrust_coefficient.v[l] = md.thrust_coefficient_N_per_radps2;
    p->max_speed_radps.v[l] = md.max_speed_radps;
  }
}

void FillLane(const Scenario& sc, std::size_t l, ChunkParams* p, ChunkContext* ctx) {
  const VehicleParams& veh = sc.vehicle;
  if (const auto* smc = std::get_if<SmcGains>(&sc.gains)) {
    SetVec(smc->outer.c, &p->gain[0], l);
    SetVec(smc->outer.k, &p->gain[3], l);
    SetVec(smc->outer.eta, &p->gain[6], l);
    SetVec(smc->outer.phi, &p->gain[9], l);
    SetVec(smc->inner.beta, &p->gain[12], l);
    SetVec(smc->inner.lambda, &p->gain[15], l);
    SetVec(smc->inner.gamma, &p->gain[18], l);
    SetVec(smc->inner.phi, &p->gain[21], l);
    p->epsilon.v[l] = smc->inner.epsilon;
  } else if (const auto* pid = std::get_if<PidGains>(&sc.gains)) {
    SetVec(pid->kp, &p->gain[0], l);
    SetVec(pid->kd, &p->gain[3], l);
    SetVec(pid->kR, &p->gain[6], l);
    SetVec(pid->kw, &p->gain[9], l);
    SetVec(pid->ki, &p->gain[12], l);
    SetVec(pid->integral_limit_mps2, &p->gain[15], l);
    SetVec(pid->kI_R, &p->gain[18], l);
    SetVec(pid->integral_limit_R_radps2, &p->gain[21], l);
  } else {
    const auto& pd = std::get<PdGains>(sc.gains);
    SetVec(pd.kp, &p->gain[0], l);
    SetVec(pd.kd, &p->gain[3], l);
    SetVec(pd.kR, &p->gain[6], l);
    SetVec(pd.kw, &p->gain[9], l);
  }
  const NominalModel model = NominalModelOf(veh);
  const ThrustVectorBound bound = ThrustBoundOf(sc.gains);
  p->tilt_bounded.v[l] = std::isfinite(bound.max_tilt_rad) ? 1.0 : 0.0;
  p->tan_max_tilt.v[l] = std::isfinite(bound.max_tilt_rad) ? std::tan(bound.max_tilt_rad) : 0.0;
  p->max_accel_mps2.v[l] = bound.max_thrust_N / model.mass_kg;
  p->mass_kg.v[l] = model.mass_kg;
  SetVec(Vec3d(model.drag_Ns_per_m / model.mass_kg), p->drag_over_mass, l);
  p->gravity_mps2.v[l] = model.gravity_mps2;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      p->inertia[3 * r + c].v[l] = model.inertia_B_kgm2(r, c);
      if (r != c && model.inertia_B_kgm2(r, c) != 0.0) p->full_nominal_inertia = true;
    }
  }
  const CascadeSettings cs = CascadeSettingsOf(sc);
  p->alpha.v[l] = cs.outer_period_s / (cs.rate_filter_time_constant_s + cs.outer_period_s);
  p->numerical_rates.v[l] = cs.rate_source == AttitudeRateSource::kNumerical ? 1.0 : 0.0;
  p->any_feedforward_rates = p->any_feedforward_rates || cs.rate_source == AttitudeRateSource::kFeedforward;
  p->propagate.v[l] = cs.propagate_attitude_reference ? 1.0 : 0.0;
  p->attitude_only.v[l] = sc.trajectory.attitude_only() ? 1.0 : 0.0;
  p->limits_enabled.v[l] = veh.motor_limits_enabled ? 1.0 : 0.0;
  p->thrust_min_N.v[l] = veh.motor_thrust_min_N;
  p->thrust_max_N.v[l] = veh.motor_thrust_max_N;
  p->arm_length_m.v[l] = veh.arm_length_m;
  p->yaw_moment_per_thrust_m.v[l] = veh.yaw_moment_per_thrust_m;
  SetActuators(sc, l, p);
  p->cos_max_tilt.v[l] = std::cos(sc.divergence.max_tilt_rad);
  p->max_position_error_m.v[l] = sc.divergence.max_position_error_m;
  p->max_angular_rate_radps.v[l] = sc.divergence.max_angular_rate_radps;
  const PlantVector x0 = Pack(sc.initial_state);
  for (int i = 0; i < 18; ++i) p->x0[i].v[l] = x0[i];

  SetAnalyticReference(sc, l, p, ctx);

  p->late_start_s = 0.5 * sc.duration_s;
  ctx->scenario[l] = &sc;
  ctx->disturbances.emplace_back(sc.disturbances, sc.duration_s);
  ctx->model_steps_left += ctx->disturbances.back().model_steps().size();
  ctx->external[l] = !(ctx->disturbances.back().no_force() && ctx->disturbances.back().no_torque());
  p->any_external = p->any_external || ctx->external[l];
  p->any_model_steps = p->any_model_steps || !ctx->disturbances.back().model_steps().empty();
}

// One chunk of `width` lanes; `index` names the scenarios (tail padded by the caller).
void RunOneChunk(std::span<const Scenario> scenarios, const std::vector<std::size_t>& index, std::size_t width,
                 std::vector<SimulationResult>* results, std::size_t n_real) {
  const Scenario& first = scenarios[index[0]];
  ChunkParams p{};  // every lane array zero, so no lane of an unused gain or a narrow target is left unset
  p.law = LawOf(first);
  p.lanes = width;
  p.dt_s = 1.0 / first.rates.inner_hz;
  p.n_steps = std::lround(first.duration_s * first.rates.inner_hz);
  p.outer_every = static_cast<int>(std::lround(first.rates.inner_hz / first.rates.outer_hz));
  p.substeps = PlantSubsteps(first);
  p.outer_period_s = 1.0 / first.rates.outer_hz;
  p.duration_s = first.duration_s;
  ChunkContext ctx;
  ctx.lanes = width;
  ctx.disturbances.reserve(width);
  ctx.results.resize(width);
  auto metrics = std::make_unique<MetricLanes>();  // value-initialised: every index at zero
  for (std::size_t l = 0; l < width; ++l) {
    FillLane(scenarios[index[l]], l, &p, &ctx);
    metrics->settle_band_m.v[l] = scenarios[index[l]].metrics.settle_band_m;
    metrics->within_band_m.v[l] = scenarios[index[l]].metrics.within_band_m;
    metrics->min_cos_tilt.v[l] = 1.0;
    for (int i = 0; i < 3; ++i) metrics->p_last_violation_t[i].v[l] = -1.0;
  }
  ctx.delay_ring.resize(4 * static_cast<std::size_t>(p.delay_slots));
  RunChunk(p, &ctx, metrics.get());
  for (std::size_t l = 0; l < n_real; ++l) (*results)[index[l]] = std::move(ctx.results[l]);
}

}  // namespace
}  // namespace batch_detail

std::string BatchUnsupportedReason(const Scenario& s) {
  if (s.state == StateSource::kEstimated) return "state: estimated runs (sensors and estimators) are not batched";
  if (s.integrator != IntegratorKind::kRk4) return "integrator: only rk4 is batched (dopri5 runs in Simulate())";
  // Sensor latency acts only in estimated-state runs, rejected above; motor lag, the
  // rotor-speed model and the computation delay run in the lanes.
  return "";
}

std::string BatchIncompatibility(const Scenario& a, const Scenario& b) {
  if (a.rates.inner_hz != b.rates.inner_hz) return "rates.inner_hz differs";
  if (a.rates.outer_hz != b.rates.outer_hz) return "rates.outer_hz differs";
  if (a.rates.substeps != b.rates.substeps) return "rates.substeps differs";
  if (a.duration_s != b.duration_s) return "duration_s differs";
  if (a.integrator != b.integrator) return "integrator differs";
  return "";
}

std::vector<SimulationResult> SimulateBatch(std::span<const Scenario> scenarios) {
  using batch_detail::LawKind;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const std::string where = "scenarios[" + std::to_string(i) + "] (" + scenarios[i].name + "): ";
    if (std::string e = ValidateScenario(scenarios[i]); !e.empty()) throw std::invalid_argument(where + e);
    if (std::string e = BatchUnsupportedReason(scenarios[i]); !e.empty()) throw std::invalid_argument(where + e);
    if (std::string e = BatchIncompatibility(scenarios[0], scenarios[i]); !e.empty()) {
      throw std::invalid_argument(where + e + " from scenarios[0]");
    }
  }
  std::vector<SimulationResult> results(scenarios.size());
  const std::size_t width = batch_detail::DispatchedLaneWidth();
  // One law and one RK4 step count per chunk (a fast motor lag takes more plant steps);
  // lanes are independent, so the grouping changes no result.
  std::vector<std::pair<LawKind, int>> kinds;
  for (const Scenario& s : scenarios) {
    const std::pair<LawKind, int> kind{batch_detail::LawOf(s), batch_detail::PlantSubsteps(s)};
    if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) kinds.push_back(kind);
  }
  for (const auto& kind : kinds) {
    std::vector<std::size_t> group;
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      if (batch_detail::LawOf(scenarios[i]) == kind.first && batch_detail::PlantSubsteps(scenarios[i]) == kind.second) {
        group.push_back(i);
      }
    }
    for (std::size_t start = 0; start < group.size(); start += width) {
      const std::size_t n_real = std::min(width, group.size() - start);
      std::vector<std::size_t> index(group.begin() + start, group.begin() + start + n_real);
      while (index.size() < width) index.push_back(index[0]);  // tail padding: copies, results dropped
      batch_detail::RunOneChunk(scenarios, index, width, &results, n_real);
    }
  }
  return results;
}

std::string BatchTargetName() { return batch_detail::DispatchedTargetName(); }

std::size_t BatchLaneWidth() { return batch_detail::DispatchedLaneWidth(); }

}  // namespace quadsmc
