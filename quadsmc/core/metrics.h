// Closed-loop performance indices accumulated while a run goes (no history kept):
// the paper's IAE, ISE, MAE (Tables 3-4), ISCI, and Table 7's experiment indices.
#pragma once

#include <array>
#include <limits>

#include "quadsmc/core/so3.h"
#include "quadsmc/core/vehicle.h"

namespace quadsmc {

struct MetricSettings {
  double settle_band_m{0.05};   ///< |e| <= band from the settling time on
  double within_band_m{0.2};    ///< share of time with |e| <= this (Table 7 uses 0.2 m)
};

/// Indices of one error signal e(t), sampled at a fixed step dt.
struct ErrorIndices {
  double iae{0.0};             ///< integral |e| dt
  double ise{0.0};             ///< integral e^2 dt
  double mae{0.0};             ///< max |e|
  double rms_last_half{std::numeric_limits<double>::quiet_NaN()};  ///< RMS over t >= T/2
  double overshoot{0.0};       ///< largest excursion past zero after the first zero crossing
  double settling_time_s{std::numeric_limits<double>::quiet_NaN()};  ///< NaN if never settled
  double min{0.0}, max{0.0};   ///< error range
  double share_within_band{0.0};
  double std_dev{0.0};
};

struct InputIndices {
  double isci{0.0};        ///< integral u^2 dt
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
  void Add(double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u, bool saturated, double cos_tilt);
  RunMetrics Finish() const;

 private:
  struct ErrorState {
    double sum_sq_late{0.0};
    double last_violation_t{-1.0};
    double mean{0.0}, m2{0.0};
    int sign0{0};
    bool crossed{false};
    long within{0};
    ErrorIndices idx;
  };
  template <bool kDistribution>
  static void AddError(ErrorState* s, double e, double t, double dt, bool late, double settle_band, double within_band,
                       double inv_n);
  template <bool kDistribution>
  void AddAll(double t, const Vec3d& e_p, const Vec3d& e_R, const Vec4d& u, bool saturated, double cos_tilt);
  static void AddAttitudeError(ErrorState* s, double e, double dt, bool late);
  static ErrorIndices FinishError(const ErrorState& s, long n, long n_late, double dt, double t_end);

  const double dt_;
  const double late_start_s_;
  const MetricSettings settings_;
  const bool error_distribution_;
  std::array<ErrorState, 3> pos_;
  std::array<ErrorState, 3> att_;
  std::array<InputIndices, 4> inputs_;
  Vec4d u_prev_{Vec4d::Zero()};
  double eR_sq_late_{0.0};
  double min_cos_tilt_{1.0};
  long n_{0};
  long n_late_{0};
  long n_saturated_{0};
};

}  // namespace quadsmc
