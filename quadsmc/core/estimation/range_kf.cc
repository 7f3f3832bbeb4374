#include "quadsmc/core/estimation/range_kf.h"

#include <cmath>
#include <stdexcept>

namespace quadsmc::estimation {

RangeKf::RangeKf(const RangeKfParams& params) : params_(params) {
  if (params_.process_variance_m2 < 0.0 || !(params_.measurement_variance_m2 > 0.0) || !(params_.gate_sigmas > 0.0)) {
    throw std::invalid_argument("RangeKfParams: q >= 0, r > 0, gate > 0");
  }
}

void RangeKf::Predict(RangeKfState* state) const {
  for (int i = 0; i < kMaxAnchors; ++i) {
    if (state->initialised[static_cast<std::size_t>(i)])
      state->var[static_cast<std::size_t>(i)] += params_.process_variance_m2;
  }
}

RangeKfResult RangeKf::Update(RangeKfState* state, int anchor_index, double measured_range) const {
  const auto i = static_cast<std::size_t>(anchor_index);
  const double r = params_.measurement_variance_m2;
  if (!state->initialised[i]) {
    state->initialised[i] = true;
    state->dis[i] = measured_range;
    state->var[i] = r;
    return RangeKfResult::kInitialised;
  }
  const double innovation = measured_range - state->dis[i];
  const double s = state->var[i] + r;
  if (innovation * innovation > params_.gate_sigmas * params_.gate_sigmas * s) return RangeKfResult::kGated;
  const double k = state->var[i] / s;
  state->dis[i] += k * innovation;
  // Joseph form (1 - k)^2 P + k^2 r; equal to (1 - k) P in exact arithmetic.
  state->var[i] = (1.0 - k) * (1.0 - k) * state->var[i] + k * k * r;
  return RangeKfResult::kFused;
}

}  // namespace quadsmc::estimation
