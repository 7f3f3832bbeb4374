#include "quadsmc/calibration/truth_interpolation.h"

#include <algorithm>

namespace quadsmc::calibration {

TruthInterpolator::TruthInterpolator(const std::vector<io::TruthPose>& truth, double max_gap)
    : truth_(truth), max_gap_(max_gap) {}

std::optional<InterpolatedPose> TruthInterpolator::At(double t) const {
  if (truth_.empty() || t < truth_.front().t_s || t > truth_.back().t_s) return std::nullopt;
  // First sample with time > t; the bracket is [hi - 1, hi].
  auto it =
      std::upper_bound(truth_.begin(), truth_.end(), t, [](double v, const io::TruthPose& p) { return v < p.t_s; });
  if (it == truth_.end()) it = truth_.end() - 1;  // t == last time
  if (it == truth_.begin()) it = truth_.begin() + 1;
  if (truth_.size() < 2) {
    InterpolatedPose p;
    p.p_WB = truth_.front().p_WB;
    p.R_WB = truth_.front().q_WB.toRotationMatrix();
    return p;
  }
  const io::TruthPose& a = *(it - 1);
  const io::TruthPose& b = *it;
  const double dt = b.t_s - a.t_s;
  // A query on a sample needs no bridge, even next to a gap.
  const io::TruthPose* exact = t == a.t_s ? &a : (t == b.t_s ? &b : nullptr);
  if (exact) {
    InterpolatedPose p;
    p.p_WB = exact->p_WB;
    p.R_WB = exact->q_WB.toRotationMatrix();
    return p;
  }
  if (dt > max_gap_) return std::nullopt;
  const double u = dt > 0.0 ? std::clamp((t - a.t_s) / dt, 0.0, 1.0) : 0.0;
  InterpolatedPose p;
  p.p_WB = (1.0 - u) * a.p_WB + u * b.p_WB;
  p.R_WB = a.q_WB.slerp(u, b.q_WB).toRotationMatrix();  // Eigen's slerp takes the short arc
  return p;
}

}  // namespace quadsmc::calibration
