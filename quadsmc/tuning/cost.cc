#include "quadsmc/tuning/cost.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace quadsmc::tuning {

const std::array<const char*, kNumTerms>& TermNames() {
  static const std::array<const char*, kNumTerms> names = {"position", "attitude", "effort", "chattering",
                                                           "saturation", "settling", "late"};
  return names;
}

RawIndices RawIndicesOf(const SimulationResult& r, TrackingNorm norm) {
  const RunMetrics& m = r.metrics;
  RawIndices x;
  const double duration = std::max(m.duration_s, 1e-9);
  double late_p_sq = 0.0;
  int tracked = 0;
  double settling_sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const ErrorIndices& e = m.position[i];
    x.position += norm == TrackingNorm::kIae ? e.iae : e.ise;
    const ErrorIndices& a = m.attitude[i];
    x.attitude += norm == TrackingNorm::kIae ? a.iae : a.ise;
    if (std::isfinite(e.rms_last_half)) late_p_sq += e.rms_last_half * e.rms_last_half;
    // An axis whose error never left the band needs no settling.
    if (e.mae > 0.0) {
      ++tracked;
      settling_sum += std::isfinite(e.settling_time_s) ? std::min(e.settling_time_s / duration, 1.0) : 1.0;
    }
  }
  x.settling = tracked > 0 ? settling_sum / tracked : 0.0;
  x.late_position = std::sqrt(late_p_sq);
  x.late_attitude = std::isfinite(m.attitude_error_rms_last_half) ? m.attitude_error_rms_last_half : 0.0;
  for (int i = 1; i < 4; ++i) {
    x.moment_isci += m.inputs[i].isci;
    x.moment_tv += m.inputs[i].chattering;
  }
  x.thrust_tv = m.inputs[0].chattering;
  x.saturation_share = m.motor_saturation_share;
  return x;
}

namespace {
// A ratio to a reference that may be zero (a planar scenario has no roll moment).
double Ratio(double value, double reference, double floor) {
  const double den = std::max(reference, floor);
  return den > 0.0 ? value / den : 0.0;
}
}  // namespace

double RunCost(const SimulationResult& r, const RawIndices& ref, const CostSettings& s, CostTerms* terms) {
  CostTerms t;
  if (r.diverged) {
    const double T = std::max(r.planned_duration_s, 1e-9);
    const double cost = s.divergence_penalty * (2.0 - std::clamp(r.diverged_at_s / T, 0.0, 1.0));
    t.values.fill(std::numeric_limits<double>::quiet_NaN());
    if (terms) *terms = t;
    return cost;
  }
  const RawIndices x = RawIndicesOf(r, s.tracking);
  const bool ise = s.tracking == TrackingNorm::kIse;
  const double pos_floor = ise ? s.floors.position * s.floors.position : s.floors.position;
  const double att_floor = ise ? s.floors.attitude * s.floors.attitude : s.floors.attitude;
  // Tiny absolute floors only guard the division; a zero reference means a zero index.
  t.values[0] = Ratio(x.position, ref.position, pos_floor);
  t.values[1] = Ratio(x.attitude, ref.attitude, att_floor);
  t.values[2] = Ratio(x.moment_isci, ref.moment_isci, 1e-12);
  t.values[3] = 0.5 * (Ratio(x.thrust_tv, ref.thrust_tv, 1e-12) + Ratio(x.moment_tv, ref.moment_tv, 1e-12));
  t.values[4] = x.saturation_share;
  t.values[5] = x.settling;
  t.values[6] = 0.5 * (Ratio(x.late_position, ref.late_position, s.floors.late_position_m) +
                       Ratio(x.late_attitude, ref.late_attitude, s.floors.late_attitude));
  const std::array<double, kNumTerms> w = s.weights.AsArray();
  double cost = 0.0;
  for (int i = 0; i < kNumTerms; ++i) cost += w[i] * t.values[i];
  if (terms) *terms = t;
  return cost;
}

double Aggregate(const std::vector<double>& costs, Aggregation how, double alpha) {
  if (costs.empty()) return 0.0;
  switch (how) {
    case Aggregation::kMean: {
      double sum = 0.0;
      for (double c : costs) sum += c;  // in order: deterministic
      return sum / static_cast<double>(costs.size());
    }
    case Aggregation::kWorst: return *std::max_element(costs.begin(), costs.end());
    case Aggregation::kCvar: {
      // Mean of the ceil((1 - alpha) n) largest costs (at least one).
      std::vector<double> sorted = costs;
      std::sort(sorted.begin(), sorted.end(), std::greater<double>());
      const auto n = static_cast<std::size_t>(
          std::max(1.0, std::ceil((1.0 - alpha) * static_cast<double>(sorted.size()) - 1e-12)));
      double sum = 0.0;
      for (std::size_t i = 0; i < n; ++i) sum += sorted[i];
      return sum / static_cast<double>(n);
    }
  }
  return 0.0;
}

std::string AggregationName(Aggregation a) {
  switch (a) {
    case Aggregation::kMean: return "mean";
    case Aggregation::kWorst: return "worst";
    case Aggregation::kCvar: return "cvar";
  }
  return "?";
}

}  // namespace quadsmc::tuning
