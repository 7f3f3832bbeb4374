// Internal to the batched engine: the plain-data interface between the SIMD
// kernel (batch_kernel.cc, compiled once per Highway target) and the scalar
// side (batch_simulator.cc). Only doubles and pointers cross it, so the kernel
// never instantiates Eigen or standard-library templates under a target's
// instruction-set attributes (which could break the one-definition rule).
#pragma once

#include <cstddef>

namespace quadsmc::batch_detail {

/// Room for the widest vector of doubles of the compiled targets (AVX-512 on
/// x86-64; the kernel checks it at compile time).
inline constexpr std::size_t kMaxLanes = 8;

/// One double per lane.
struct alignas(64) LaneArray {
  double v[kMaxLanes];
};

enum class LawKind { kSmc, kPd, kPid };

/// What a chunk of lanes does not change during the run. Entries are per lane.
struct ChunkParams {
  LawKind law{LawKind::kSmc};
  std::size_t lanes{0};  ///< lanes in use (the vector width)
  double dt_s{0.0};
  long n_steps{0};
  int outer_every{1};
  int substeps{1};  ///< RK4 steps per inner period, shared by the chunk's lanes (PlantSubsteps)
  double outer_period_s{0.0};
  double duration_s{0.0};
  bool any_external{false};     ///< some lane has an additive force or torque
  bool any_model_steps{false};  ///< some lane has a mass or inertia step
  double late_start_s{0.0};     ///< metrics: the late half starts here

  // Gains. SMC: c 0-2, k 3-5, eta 6-8, phi_outer 9-11, beta 12-14, lambda 15-17,
  // gamma 18-20, phi_inner 21-23; PD: kp 0-2, kd 3-5, kR 6-8, kw 9-11; PID: the PD's,
  // then ki 12-14, integral_limit_mps2 15-17, kI_R 18-20, integral_limit_R_radps2 21-23.
  LaneArray gain[24];
  LaneArray epsilon;
  // The outer laws' ThrustVectorBound: tilt_bounded 1.0 where max_tilt_rad is finite, its tangent, and
  // max_thrust_N / mass (+inf where the thrust is not bounded).
  LaneArray tilt_bounded, tan_max_tilt, max_accel_mps2;
  // The controller's nominal model.
  LaneArray mass_kg, drag_over_mass[3], gravity_mps2, inertia[9];
  bool full_nominal_inertia{false};  ///< some lane's nominal inertia has a non-zero off-diagonal entry
  // Cascade settings (flags are 1.0 or 0.0).
  LaneArray alpha, numerical_rates, propagate, attitude_only;
  // Motors.
  LaneArray limits_enabled, thrust_min_N, thrust_max_N, arm_length_m, yaw_moment_per_thrust_m;
  // Actuator dynamics (ActuatorModel): lanes with a computation delay, a motor lag or the
  // rotor-speed model (flags 1.0 or 0.0); the others apply their command at once.
  LaneArray actuated, lagged, rotor_speed;
  LaneArray delay_periods;       ///< whole inner periods (0 on lanes without a delay)
  LaneArray lag_decay_per_s;     ///< 1 / tau on lagged lanes, else 0
  LaneArray lag_exp_dt;          ///< exp(-dt / tau) on lagged lanes, else 0
  LaneArray thrust_coefficient;  ///< k_f on rotor-speed lanes, else 1
  LaneArray max_speed_radps;     ///< the rotor-speed limit on rotor-speed lanes
  bool any_actuated{false};      ///< some lane has actuator dynamics
  bool any_lagged{false};        ///< some lane has a motor lag (its inputs change inside a step)
  bool any_rotor_speed{false};   ///< some lane has the rotor-speed model
  int delay_slots{0};            ///< the longest delay of the chunk: slots of DelayRing
  // Divergence limits.
  LaneArray cos_max_tilt, max_position_error_m, max_angular_rate_radps;
  LaneArray x0[18];

  // Periodic references (helix, vertical circle) evaluated over lanes in the kernel:
  // p = p0 + lin t + r (cos(w t) u + sin(w t) v), yaw = yaw0 + yaw_rate t. Lanes with
  // another reference (flag 0) are evaluated lane by lane through EvaluateReferences.
  LaneArray analytic, ref_p0[3], ref_lin[3], ref_u[3], ref_v[3], ref_radius_m, ref_omega_radps, ref_yaw0_rad,
      ref_yaw_rate_radps;
  bool any_scalar_reference{false};   ///< some lane is not analytic
  bool any_feedforward_rates{false};  ///< some lane takes its attitude rates from the feedforward
};

/// The true vehicle the plant integrates (changes at mass or inertia steps).
struct PlantLanes {
  LaneArray inv_mass, drag[3], gravity_mps2, inertia[9], inertia_inv[9];
  LaneArray rotor_drag[3];     ///< D (B) per lane; 0 where the vehicle has none
  bool any_rotor_drag{false};  ///< some lane has D != 0 (else the term is skipped)
  /// Some lane's inertia or its inverse has a non-zero off-diagonal entry (else the products
  /// with them skip the zero terms, which change no bit but the sign of an exact zero).
  bool any_full_inertia{false};
};

/// The reference of one step, per lane.
struct ReferenceLanes {
  LaneArray p[3], v[3], a[3], cos_yaw, sin_yaw;
  LaneArray j[3], s[3], yaw, yaw_rate, yaw_acc;  ///< analytic lanes at outer steps (for the feedforward)
  LaneArray needs_feedforward;                   ///< 1.0 where ff_* below are filled
  LaneArray ff_R[9], ff_w[3], ff_dw[3];          ///< FeedforwardAttitude (row-major R)
  LaneArray att_R[9], att_w[3], att_dw[3];       ///< attitude-only lanes: EvaluateAttitude
};

/// The online metrics of every lane (the state of MetricsAccumulator, one
/// double per lane; counts are whole numbers held in doubles).
struct MetricLanes {
  LaneArray settle_band_m, within_band_m;  // settings
  // Position error per world axis.
  LaneArray p_iae[3], p_ise[3], p_mae[3], p_min[3], p_max[3], p_sum_sq_late[3], p_last_violation_t[3], p_within[3],
      p_sign0[3], p_crossed[3], p_overshoot[3], p_mean[3], p_m2[3];
  // Attitude error per body axis (the first sample is its min and max, as in MetricsAccumulator).
  LaneArray r_iae[3], r_ise[3], r_mae[3], r_first[3], r_sum_sq_late[3];
  // Inputs.
  LaneArray isci[4], max_abs[4], chattering[4], u_prev[4];
  LaneArray eR_sq_late, min_cos_tilt, n, n_late, n_saturated;
};

/// Opaque per-chunk scalar services (scenarios, disturbances, metrics, results).
struct ChunkContext;

/// Fills `out` for the active lanes at time t: the position always, the rest
/// when `outer`, for lanes whose reference is not analytic (the kernel fills
/// those); the feedforward attitude where it is read, for every lane (from the
/// kernel's values on analytic lanes).
void EvaluateReferences(ChunkContext* ctx, double t, bool outer, bool first_outer, const LaneArray& active,
                        ReferenceLanes* out);
/// External force (W) and torque (B) of every lane with disturbances, at t.
void EvaluateExternal(ChunkContext* ctx, double t, LaneArray force_W[3], LaneArray torque_B[3]);
/// Applies the mass and inertia steps due at t to `plant`.
void ApplyModelSteps(ChunkContext* ctx, double t, PlantLanes* plant);
/// LogSO3 of each of `lanes` rotations (row-major), lane by lane.
void LogSO3Lanes(const LaneArray R[9], std::size_t lanes, LaneArray out[3]);
/// Marks `lane` diverged at t (why: a static string) with the state and the
/// metrics it had then.
void MarkDiverged(ChunkContext* ctx, std::size_t lane, double t, const char* why, const LaneArray x[18],
                  const MetricLanes& metrics);
/// Stores the final state and the metrics of every lane still running.
void Finish(ChunkContext* ctx, const LaneArray x[18], const LaneArray& active, const MetricLanes& metrics);

/// The chunk's ring of delayed commands: delay_slots x 4 entries (slot-major,
/// then the inputs u1..u4), owned by the context.
LaneArray* DelayRing(ChunkContext* ctx);

/// Runs one chunk on the best target the CPU supports (dynamic dispatch).
void RunChunk(const ChunkParams& params, ChunkContext* ctx, MetricLanes* metrics);
/// Lanes per vector of doubles on the dispatched target.
std::size_t DispatchedLaneWidth();
/// Name of the dispatched target ("AVX3", "AVX2", "EMU128", ...).
const char* DispatchedTargetName();

}  // namespace quadsmc::batch_detail
