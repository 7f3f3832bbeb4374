#include "quadsmc/core/metrics.h"

#include <algorithm>
#include <cmath>

#include "quadsmc/core/cpu_dispatch.h"

namespace quadsmc {
namespace {

using metrics_detail::AddArgs;
using metrics_detail::kW;
using metrics_detail::Lanes;
using metrics_detail::State;

// One sample. Every index is written as a select, not a branch, so each loop
// below is a few vector instructions; the operations on each entry are those
// of the textbook per-axis update: |e| dt and e^2 dt summed, the running max,
// min and max of e, the last time outside the settling band, the count within
// the band, the overshoot past the first significant sign, Welford's variance.
template <bool kDistribution>
[[gnu::always_inline]] inline void AddSample(State* __restrict s, const AddArgs& args, double t, const Vec3d& e_p,
                                             const Vec3d& e_R, const Vec4d& u, bool saturated, double cos_tilt) {
  const AddArgs a = args;  // a local copy: the stores into *s below cannot change it
  const bool late = t >= a.late_start_s - 1e-12;
  ++s->n;
  if (late) ++s->n_late;
  const Lanes ep{e_p[0], e_p[1], e_p[2], 0.0};
  const Lanes eR{e_R[0], e_R[1], e_R[2], 0.0};
  if (s->n == 1) {
    s->p_min = s->p_max = ep;
    s->a_first = eR;
  }
  const double dt = a.dt;
  for (int i = 0; i < kW; ++i) {
    const double e = ep[i];
    const double abs_e = std::abs(e);
    s->p_iae[i] += abs_e * dt;
    s->p_ise[i] += e * e * dt;
    s->p_mae[i] = s->p_mae[i] < abs_e ? abs_e : s->p_mae[i];
    s->p_last_violation_t[i] = abs_e > a.settle_band_m ? t : s->p_last_violation_t[i];
  }
  if constexpr (kDistribution) {
    const double inv_n = 1.0 / static_cast<double>(s->n);
    for (int i = 0; i < kW; ++i) {
      const double e = ep[i];
      s->p_min[i] = e < s->p_min[i] ? e : s->p_min[i];
      s->p_max[i] = s->p_max[i] < e ? e : s->p_max[i];
      s->p_within[i] += std::abs(e) <= a.within_band_m ? 1 : 0;
      // Welford's running variance; samples are equally spaced, so it is the time-weighted one.
      const double delta = e - s->p_mean[i];
      s->p_mean[i] += delta * inv_n;
      s->p_m2[i] += delta * (e - s->p_mean[i]);
    }
  }
  // Overshoot: once the error has changed sign with respect to its first
  // significant value, record how far it goes on the other side. Before that
  // value sign0 is 0 and the opposite excursion is +-0 (never > 0).
  for (int i = 0; i < kW; ++i) {
    const double e = ep[i];
    const bool first = (s->p_sign0[i] == 0.0) & (std::abs(e) > 1e-9);
    const double sign_e = e > 0 ? 1.0 : -1.0;
    const double sign0 = first ? sign_e : s->p_sign0[i];
    s->p_sign0[i] = sign0;
    const double opposite = -sign0 * e;
    const double crossed = opposite > 0.0 ? 1.0 : s->p_crossed[i];
    s->p_crossed[i] = crossed;
    const double larger = s->p_overshoot[i] < opposite ? opposite : s->p_overshoot[i];
    s->p_overshoot[i] = crossed != 0.0 ? larger : s->p_overshoot[i];
  }
  for (int i = 0; i < kW; ++i) {
    const double e = eR[i];
    const double abs_e = std::abs(e);
    s->a_iae[i] += abs_e * dt;
    s->a_ise[i] += e * e * dt;
    s->a_mae[i] = s->a_mae[i] < abs_e ? abs_e : s->a_mae[i];
  }
  if (late) {
    for (int i = 0; i < kW; ++i) s->p_sum_sq_late[i] += ep[i] * ep[i];
    for (int i = 0; i < kW; ++i) s->a_sum_sq_late[i] += eR[i] * eR[i];
    s->eR_sq_late += e_R.squaredNorm();
  }
  const Lanes uj{u[0], u[1], u[2], u[3]};
  for (int j = 0; j < kW; ++j) {
    s->u_isci[j] += uj[j] * uj[j] * dt;
    const double abs_u = std::abs(uj[j]);
    s->u_max_abs[j] = s->u_max_abs[j] < abs_u ? abs_u : s->u_max_abs[j];
  }
  if (s->n > 1) {
    for (int j = 0; j < kW; ++j) s->u_chattering[j] += std::abs(uj[j] - s->u_prev[j]);
  }
  s->u_prev = uj;
  if (saturated) ++s->n_saturated;
  s->min_cos_tilt = cos_tilt < s->min_cos_tilt ? cos_tilt : s->min_cos_tilt;
}

// The same update axis by axis with branches, for the baseline x86-64 build:
// without SSE4.1's blend the selects above cost more than the branches they
// replace (8.2 M against 6.9 M instructions on the 20 s helix). The same
// operations on each entry, so the same bits as AddSample
// (tests/core/cpu_dispatch_test.cc compares the two builds bit for bit).
template <bool kDistribution>
void AddBaseline(State* __restrict s, const AddArgs& args, double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u,
                 bool saturated, double cos_tilt) {
  const AddArgs a = args;
  const bool late = t >= a.late_start_s - 1e-12;
  ++s->n;
  if (late) ++s->n_late;
  const double inv_n = kDistribution ? 1.0 / static_cast<double>(s->n) : 0.0;
  const double dt = a.dt;
  for (int i = 0; i < 3; ++i) {
    if (s->n == 1) {
      s->p_min[i] = s->p_max[i] = e_p[i];
      s->a_first[i] = e_R[i];
    }
    const double e = e_p[i];
    const double abs_e = std::abs(e);
    s->p_iae[i] += abs_e * dt;
    s->p_ise[i] += e * e * dt;
    s->p_mae[i] = std::max(s->p_mae[i], abs_e);
    if constexpr (kDistribution) {
      s->p_min[i] = std::min(s->p_min[i], e);
      s->p_max[i] = std::max(s->p_max[i], e);
    }
    if (late) s->p_sum_sq_late[i] += e * e;
    if (abs_e > a.settle_band_m) s->p_last_violation_t[i] = t;
    if constexpr (kDistribution) {
      if (abs_e <= a.within_band_m) ++s->p_within[i];
    }
    if (s->p_sign0[i] == 0.0 && abs_e > 1e-9) s->p_sign0[i] = e > 0 ? 1.0 : -1.0;
    if (s->p_sign0[i] != 0.0) {
      const double opposite = -s->p_sign0[i] * e;
      if (opposite > 0.0) s->p_crossed[i] = 1.0;
      if (s->p_crossed[i] != 0.0) s->p_overshoot[i] = std::max(s->p_overshoot[i], opposite);
    }
    if constexpr (kDistribution) {
      const double delta = e - s->p_mean[i];
      s->p_mean[i] += delta * inv_n;
      s->p_m2[i] += delta * (e - s->p_mean[i]);
    }
    const double r = e_R[i];
    const double abs_r = std::abs(r);
    s->a_iae[i] += abs_r * dt;
    s->a_ise[i] += r * r * dt;
    s->a_mae[i] = std::max(s->a_mae[i], abs_r);
    if (late) s->a_sum_sq_late[i] += r * r;
  }
  if (late) s->eR_sq_late += e_R.squaredNorm();
  for (int j = 0; j < 4; ++j) {
    s->u_isci[j] += u[j] * u[j] * dt;
    s->u_max_abs[j] = std::max(s->u_max_abs[j], std::abs(u[j]));
    if (s->n > 1) s->u_chattering[j] += std::abs(u[j] - s->u_prev[j]);
  }
  for (int j = 0; j < 4; ++j) s->u_prev[j] = u[j];
  if (saturated) ++s->n_saturated;
  s->min_cos_tilt = std::min(s->min_cos_tilt, cos_tilt);
}

#if QUADSMC_HAS_AVX2_CLONES
// The same update built for AVX2: the same bits (quadsmc/core/cpu_dispatch.h).
template <bool kDistribution>
QUADSMC_AVX2_CLONE void AddAvx2(State* __restrict s, const AddArgs& args, double t, const Vec3d& e_p, const Vec3d& e_R,
                                const Vec4d& u, bool saturated, double cos_tilt) {
  AddSample<kDistribution>(s, args, t, e_p, e_R, u, saturated, cos_tilt);
}
#endif

// Indices of one error signal from the sums of entry i.
ErrorIndices FinishError(double iae, double ise, double mae, double sum_sq_late, double last_violation_t, long n_late,
                         double dt, double t_end) {
  ErrorIndices x;
  x.iae = iae;
  x.ise = ise;
  x.mae = mae;
  if (n_late > 0) x.rms_last_half = std::sqrt(sum_sq_late / static_cast<double>(n_late));
  // Settled at the first sample after the last violation, if that lies inside the run.
  const double settle = last_violation_t < 0.0 ? 0.0 : last_violation_t + dt;
  if (settle < t_end - 0.5 * dt) x.settling_time_s = settle;
  return x;
}

// The update for this CPU and option, chosen once per run.
metrics_detail::AddFn ChooseAdd(bool error_distribution) {
#if QUADSMC_HAS_AVX2_CLONES
  if (UseAvx2()) return error_distribution ? &AddAvx2<true> : &AddAvx2<false>;
#endif
  return error_distribution ? &AddBaseline<true> : &AddBaseline<false>;
}

}  // namespace

MetricsAccumulator::MetricsAccumulator(double dt_s, double planned_duration_s, const MetricSettings& settings,
                                       bool error_distribution)
    : dt_(dt_s),
      args_{dt_s, 0.5 * planned_duration_s, settings.settle_band_m, settings.within_band_m},
      error_distribution_(error_distribution),
      add_(ChooseAdd(error_distribution)) {}

RunMetrics MetricsAccumulator::Finish() const {
  RunMetrics m;
  const State& s = s_;
  const long n = s.n;
  const double t_end = static_cast<double>(n) * dt_;
  for (int i = 0; i < 3; ++i) {
    ErrorIndices& p = m.position[i];
    p = FinishError(s.p_iae[i], s.p_ise[i], s.p_mae[i], s.p_sum_sq_late[i], s.p_last_violation_t[i], s.n_late, dt_,
                    t_end);
    p.overshoot = s.p_overshoot[i];
    if (!error_distribution_) {
      p.min = p.max = p.share_within_band = p.std_dev = std::numeric_limits<double>::quiet_NaN();
    } else {
      p.min = s.p_min[i];
      p.max = s.p_max[i];
      if (n > 0) {
        p.share_within_band = static_cast<double>(s.p_within[i]) / static_cast<double>(n);
        p.std_dev = std::sqrt(s.p_m2[i] / static_cast<double>(n));
      }
    }
    // The attitude error keeps no distribution: its range is its first sample,
    // it is never outside a settling band, and its spread is reported as zero.
    ErrorIndices& r = m.attitude[i];
    r = FinishError(s.a_iae[i], s.a_ise[i], s.a_mae[i], s.a_sum_sq_late[i], -1.0, s.n_late, dt_, t_end);
    r.min = r.max = s.a_first[i];
    if (n > 0) r.share_within_band = r.std_dev = 0.0;
  }
  for (int j = 0; j < 4; ++j) {
    m.inputs[j].isci = s.u_isci[j];
    m.inputs[j].max_abs = s.u_max_abs[j];
    m.inputs[j].chattering = s.u_chattering[j];
  }
  if (t_end > 0.0) {
    for (auto& in : m.inputs) in.chattering /= t_end;
  }
  if (s.n_late > 0) m.attitude_error_rms_last_half = std::sqrt(s.eR_sq_late / static_cast<double>(s.n_late));
  m.max_tilt_rad = std::acos(std::clamp(s.min_cos_tilt, -1.0, 1.0));
  m.motor_saturation_share = n > 0 ? static_cast<double>(s.n_saturated) / static_cast<double>(n) : 0.0;
  m.duration_s = t_end;
  return m;
}

}  // namespace quadsmc
