// Closed-loop performance indices accumulated while a run goes (no history kept):
// the paper's IAE, ISE, MAE (Tables 3-4), ISCI, and Table 7's experiment indices.
#pragma once

#include <array>
#include <limits>

#include "quadsmc/core/so3.h"
#include "quadsmc/core/vehicle.h"

namespace quadsmc {

struct MetricSettings {
  double settle_band_m{0.05};  ///< |e| <= band from the settling time on
  double within_band_m{0.2};   ///< share of time with |e| <= this (Table 7 uses 0.2 m)
};

/// Indices of one error signal e(t), sampled at a fixed step dt.
struct ErrorIndices {
  double iae{0.0};                                                 ///< integral |e| dt
  double ise{0.0};                                                 ///< integral e^2 dt
  double mae{0.0};                                                 ///< max |e|
  double rms_last_half{std::numeric_limits<double>::quiet_NaN()};  ///< RMS over t >= T/2
  double overshoot{0.0};  ///< largest excursion past zero after the first zero crossing
  double settling_time_s{std::numeric_limits<double>::quiet_NaN()};  ///< NaN if never settled
  double min{0.0}, max{0.0};                                         ///< error range
  double share_within_band{0.0};
  double std_dev{0.0};
};

struct InputIndices {
  double isci{0.0};  ///< integral u^2 dt
  double max_abs{0.0};
  double chattering{0.0};  ///< total variation per second: sum |u_k - u_{k-1}| / T
};

struct RunMetrics {
  std::array<ErrorIndices, 3> position;  ///< e_p = p_d - p per world axis [m]
  std::array<ErrorIndices, 3> attitude;  ///< e_R components [-]: iae, ise, mae, rms_last_half only
  std::array<InputIndices, 4> inputs;    ///< u1 [N], u2..u4 [N m]
  double attitude_error_rms_last_half{std::numeric_limits<double>::quiet_NaN()};  ///< |e_R|
  double max_tilt_rad{0.0};
  double motor_saturation_share{0.0};
  double duration_s{0.0};  ///< time actually simulated
};

namespace metrics_detail {

// The accumulator's state, laid out axis by axis in arrays of four (the
// fourth entry of the three-axis signals is padding that is never read), so
// that one sample's update is a handful of short loops the compiler turns
// into vector operations without branches; each entry is updated with the
// same IEEE operations, in the same order, as a per-axis update would be.
inline constexpr int kW = 4;
using Lanes = std::array<double, kW>;
struct State {
  // Position error per world axis.
  Lanes p_iae{}, p_ise{}, p_mae{}, p_min{}, p_max{}, p_sum_sq_late{};
  Lanes p_last_violation_t{-1.0, -1.0, -1.0, -1.0};
  Lanes p_mean{}, p_m2{};
  Lanes p_sign0{};    // sign of the first significant error: +1, -1, 0 before it
  Lanes p_crossed{};  // 1 once the error has had the opposite sign
  Lanes p_overshoot{};
  std::array<long, kW> p_within{};
  // Attitude error per body axis (the first sample is its min and max).
  Lanes a_iae{}, a_ise{}, a_mae{}, a_sum_sq_late{}, a_first{};
  // Inputs u1..u4.
  Lanes u_isci{}, u_max_abs{}, u_chattering{}, u_prev{};
  double eR_sq_late{0.0};
  double min_cos_tilt{1.0};
  long n{0};
  long n_late{0};
  long n_saturated{0};
};

/// What one update reads besides the sample.
struct AddArgs {
  double dt;
  double late_start_s;
  double settle_band_m;
  double within_band_m;
};

/// One sample's update (a baseline and an AVX2 build, chosen once per run).
using AddFn = void (*)(State*, const AddArgs&, double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u,
                       bool saturated, double cos_tilt);

}  // namespace metrics_detail

/// Online accumulator: Add() once per control step, Finish() at the end.
class MetricsAccumulator {
 public:
  /// @param error_distribution false: skips min, max, share_within_band and
  ///   std_dev of the position errors (Finish() reports them as NaN), for a
  ///   caller whose cost reads none of them; every other index is unchanged
  ///   bit for bit.
  MetricsAccumulator(double dt_s, double planned_duration_s, const MetricSettings& settings,
                     bool error_distribution = true);

  /// @param cos_tilt e3 . R_WB e3 (the cosine of the tilt angle).
  void Add(double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u, bool saturated, double cos_tilt) {
    add_(&s_, args_, t, e_p, e_R, u, saturated, cos_tilt);
  }
  RunMetrics Finish() const;

 private:
  const double dt_;
  const metrics_detail::AddArgs args_;
  const bool error_distribution_;
  const metrics_detail::AddFn add_;
  metrics_detail::State s_;
};

}  // namespace quadsmc
