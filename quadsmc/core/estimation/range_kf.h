// Per-anchor range Kalman filter, eq. (38) of Xia et al. 2017:
//
//   dis_{k+1} = dis_k + zeta_k,   zeta ~ N(0, q)       (random walk, per UWB step)
//   dis^m_k   = dis_k + v_k,      v    ~ N(0, r)
//
// The anchors are independent (the paper's covariances are diagonal), so the
// 4x4 filter is N scalar filters. The paper's values: q = 1e-4 m^2 per step,
// r = 0.018 m^2.
#pragma once

#include <array>
#include <limits>

#include "quadsmc/core/estimation/uwb_model.h"

namespace quadsmc::estimation {

struct RangeKfParams {
  double process_variance_m2{1e-4};       ///< q [m^2 per step] (eq. 38, E(zeta zeta^T))
  double measurement_variance_m2{0.018};  ///< r [m^2] (eq. 38, E(v v^T))
  /// Innovation gate in sigmas of the innovation; infinity disables it. A
  /// gated range is not fused (an NLOS outlier, say) and the prediction stays.
  double gate_sigmas{std::numeric_limits<double>::infinity()};
};

struct RangeKfState {
  std::array<double, kMaxAnchors> dis{};    ///< filtered ranges [m]
  std::array<double, kMaxAnchors> var{};    ///< their variances [m^2]
  std::array<bool, kMaxAnchors> initialised{};
};

enum class RangeKfResult { kInitialised, kFused, kGated };

class RangeKf {
 public:
  explicit RangeKf(const RangeKfParams& params = RangeKfParams{});

  /// One time step of eq. (38) for every initialised anchor: var += q.
  void Predict(RangeKfState* state) const;

  /// Fuses a measured range of anchor i (0 <= i < kMaxAnchors). The first
  /// measurement of an anchor initialises it with variance r.
  RangeKfResult Update(RangeKfState* state, int anchor_index, double measured_range) const;

  const RangeKfParams& params() const { return params_; }

 private:
  const RangeKfParams params_;
};

}  // namespace quadsmc::estimation
