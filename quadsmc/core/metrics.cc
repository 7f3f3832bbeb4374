#include "quadsmc/core/metrics.h"

#include <algorithm>
#include <cmath>

namespace quadsmc {

MetricsAccumulator::MetricsAccumulator(double dt_s, double planned_duration_s, const MetricSettings& settings,
                                       bool error_distribution)
    : dt_(dt_s),
      late_start_s_(0.5 * planned_duration_s),
      settings_(settings),
      error_distribution_(error_distribution) {}

inline void MetricsAccumulator::AddAttitudeError(ErrorState* s, double e, double dt, bool late) {
  const double a = std::abs(e);
  ErrorIndices& x = s->idx;
  x.iae += a * dt;
  x.ise += e * e * dt;
  x.mae = std::max(x.mae, a);
  if (late) s->sum_sq_late += e * e;
}

template <bool kDistribution>
inline void MetricsAccumulator::AddError(ErrorState* s, double e, double t, double dt, bool late, double settle_band,
                                         double within_band, double inv_n) {
  const double a = std::abs(e);
  ErrorIndices& x = s->idx;
  x.iae += a * dt;
  x.ise += e * e * dt;
  x.mae = std::max(x.mae, a);
  if constexpr (kDistribution) {
    x.min = std::min(x.min, e);
    x.max = std::max(x.max, e);
  }
  if (late) s->sum_sq_late += e * e;
  if (a > settle_band) s->last_violation_t = t;
  if constexpr (kDistribution) {
    if (a <= within_band) ++s->within;
  }
  // Overshoot: once the error has changed sign with respect to its first
  // significant value, record how far it goes on the other side.
  if (s->sign0 == 0 && a > 1e-9) s->sign0 = e > 0 ? 1 : -1;
  if (s->sign0 != 0) {
    const double opposite = -s->sign0 * e;
    if (opposite > 0.0) s->crossed = true;
    if (s->crossed) x.overshoot = std::max(x.overshoot, opposite);
  }
  if constexpr (kDistribution) {
    // Welford's running variance; samples are equally spaced, so it is the time-weighted one.
    const double delta = e - s->mean;
    s->mean += delta * inv_n;
    s->m2 += delta * (e - s->mean);
  }
}

void MetricsAccumulator::Add(double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u, bool saturated,
                             double cos_tilt) {
  // One branch per sample; the two bodies are compiled apart.
  if (error_distribution_) {
    AddAll<true>(t, e_p, e_R, u, saturated, cos_tilt);
  } else {
    AddAll<false>(t, e_p, e_R, u, saturated, cos_tilt);
  }
}

template <bool kDistribution>
inline void MetricsAccumulator::AddAll(double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u, bool saturated,
                                       double cos_tilt) {
  const bool late = t >= late_start_s_ - 1e-12;
  ++n_;
  if (late) ++n_late_;
  const double inv_n = kDistribution ? 1.0 / static_cast<double>(n_) : 0.0;
  for (int i = 0; i < 3; ++i) {
    if (n_ == 1) {
      pos_[i].idx.min = pos_[i].idx.max = e_p[i];
      att_[i].idx.min = att_[i].idx.max = e_R[i];
    }
    AddError<kDistribution>(&pos_[i], e_p[i], t, dt_, late, settings_.settle_band_m, settings_.within_band_m, inv_n);
    AddAttitudeError(&att_[i], e_R[i], dt_, late);
  }
  if (late) eR_sq_late_ += e_R.squaredNorm();
  for (int j = 0; j < 4; ++j) {
    InputIndices& in = inputs_[j];
    in.isci += u[j] * u[j] * dt_;
    in.max_abs = std::max(in.max_abs, std::abs(u[j]));
    if (n_ > 1) in.chattering += std::abs(u[j] - u_prev_[j]);
  }
  u_prev_ = u;
  if (saturated) ++n_saturated_;
  min_cos_tilt_ = std::min(min_cos_tilt_, cos_tilt);
}

ErrorIndices MetricsAccumulator::FinishError(const ErrorState& s, long n, long n_late, double dt, double t_end) {
  ErrorIndices x = s.idx;
  if (n_late > 0) x.rms_last_half = std::sqrt(s.sum_sq_late / static_cast<double>(n_late));
  // Settled at the first sample after the last violation, if that lies inside the run.
  const double settle = s.last_violation_t < 0.0 ? 0.0 : s.last_violation_t + dt;
  if (settle < t_end - 0.5 * dt) x.settling_time_s = settle;
  if (n > 0) {
    x.share_within_band = static_cast<double>(s.within) / static_cast<double>(n);
    x.std_dev = std::sqrt(s.m2 / static_cast<double>(n));
  }
  return x;
}

RunMetrics MetricsAccumulator::Finish() const {
  RunMetrics m;
  const double t_end = static_cast<double>(n_) * dt_;
  for (int i = 0; i < 3; ++i) {
    m.position[i] = FinishError(pos_[i], n_, n_late_, dt_, t_end);
    m.attitude[i] = FinishError(att_[i], n_, n_late_, dt_, t_end);
    if (!error_distribution_) {
      ErrorIndices& x = m.position[i];
      x.min = x.max = x.share_within_band = x.std_dev = std::numeric_limits<double>::quiet_NaN();
    }
  }
  m.inputs = inputs_;
  if (t_end > 0.0) {
    for (auto& in : m.inputs) in.chattering /= t_end;
  }
  if (n_late_ > 0) m.attitude_error_rms_last_half = std::sqrt(eR_sq_late_ / static_cast<double>(n_late_));
  m.max_tilt_rad = std::acos(std::clamp(min_cos_tilt_, -1.0, 1.0));
  m.motor_saturation_share = n_ > 0 ? static_cast<double>(n_saturated_) / static_cast<double>(n_) : 0.0;
  m.duration_s = t_end;
  return m;
}

}  // namespace quadsmc
