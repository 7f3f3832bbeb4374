#include "quadsmc/core/estimation/uwb_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace quadsmc::estimation {

UwbModel::UwbModel(std::vector<UwbAnchor> anchors, const UwbSpec& spec) : anchors_(std::move(anchors)), spec_(spec) {
  if (anchors_.empty() || static_cast<int>(anchors_.size()) > kMaxAnchors) {
    throw std::invalid_argument("UwbModel: need 1 to kMaxAnchors anchors");
  }
  if (!(spec_.rate_hz > 0.0) || spec_.noise_variance_m2 < 0.0 || !(spec_.nlos_scale_m >= 0.0) ||
      !(spec_.nlos_shape > 0.0) || spec_.dropout_probability < 0.0 || spec_.dropout_probability > 1.0 ||
      spec_.nlos_probability < 0.0 || spec_.nlos_probability > 1.0) {
    throw std::invalid_argument("UwbSpec: rate > 0, variance >= 0, probabilities in [0, 1], nlos_shape > 0");
  }
}

UwbModelState UwbModel::InitialState(std::uint64_t seed) const {
  UwbModelState s;
  s.rng = Rng(seed);
  return s;
}

double UwbModel::TagAnisotropy(const TrueKinematics& truth, int anchor_index) const {
  if (spec_.tag_anisotropy_B_m.isZero(0.0)) return 0.0;
  const Vec3d p_WT = truth.p_WB + truth.R_WB * spec_.tag_offset_B_m;
  const Vec3d d_W = anchors_[static_cast<std::size_t>(anchor_index)].p_WA - p_WT;
  const double d = d_W.norm();
  if (!(d > 1e-9)) return 0.0;  // tag at the anchor: no direction
  return TagAnisotropyBias(spec_.tag_anisotropy_B_m, truth.R_WB.transpose() * (d_W / d));
}

double UwbModel::TrueDistance(const TrueKinematics& truth, int anchor_index) const {
  const Vec3d p_WT = truth.p_WB + truth.R_WB * spec_.tag_offset_B_m;
  return (p_WT - anchors_[static_cast<std::size_t>(anchor_index)].p_WA).norm();
}

int UwbModel::Sample(const TrueKinematics& truth, double t, UwbModelState* state, std::span<UwbRange> out) const {
  const double period = 1.0 / spec_.rate_hz;
  if (!state->started) {
    state->started = true;
    state->t_next = t;
  }
  // Half a nanosecond of slack so that a caller stepping by exactly 1/rate
  // does not miss a slot to round-off.
  constexpr double kSlack = 5e-10;
  if (t + kSlack < state->t_next) return 0;
  const double slots_late = std::floor((t + kSlack - state->t_next) / period);
  state->t_next += (slots_late + 1.0) * period;

  const int n = num_anchors();
  const int first = spec_.schedule == UwbSchedule::kRoundRobin ? state->next_anchor : 0;
  const int count = spec_.schedule == UwbSchedule::kRoundRobin ? 1 : n;
  if (spec_.schedule == UwbSchedule::kRoundRobin) state->next_anchor = (state->next_anchor + 1) % n;

  const double sigma = std::sqrt(spec_.noise_variance_m2);
  int written = 0;
  for (int k = 0; k < count; ++k) {
    const int i = (first + k) % n;
    // Draw every random number whether or not the range survives, so that the
    // stream (and hence every other range) does not depend on the dropouts.
    const bool dropped = state->rng.Bernoulli(spec_.dropout_probability);
    const bool nlos = state->rng.Bernoulli(spec_.nlos_probability);
    const double u = state->rng.UniformOpen0();
    const double noise = sigma * state->rng.Normal();
    if (dropped || written >= static_cast<int>(out.size())) continue;
    // Lomax by inversion: o = scale (u^(-1/alpha) - 1), u in (0, 1].
    const double excess = nlos ? spec_.nlos_scale_m * (std::pow(u, -1.0 / spec_.nlos_shape) - 1.0) : 0.0;
    const UwbAnchor& a = anchors_[static_cast<std::size_t>(i)];
    UwbRange& r = out[static_cast<std::size_t>(written++)];
    r.t_s = t;
    r.anchor_index = i;
    r.anchor_id = a.id;
    r.range_m = std::max(0.0, TrueDistance(truth, i) + a.range_bias_m + TagAnisotropy(truth, i) + noise + excess);
    r.nlos = nlos;
  }
  return written;
}

}  // namespace quadsmc::estimation
