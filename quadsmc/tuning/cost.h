// The tuning cost of one closed-loop run and its aggregation over a scenario set.
// Every term is dimensionless: tracking, effort, chattering and late-window
// terms are ratios to the same index of a reference controller (the start
// gains unless the config says otherwise) on the same scenario, so a term of
// 1 means "as good as the reference" and a weight is the price of that ratio.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "quadsmc/core/simulator.h"

namespace quadsmc::tuning {

enum class TrackingNorm { kIae, kIse };
enum class Aggregation { kMean, kWorst, kCvar };

inline constexpr int kNumTerms = 7;
/// Term names in the order of CostTerms::values.
const std::array<const char*, kNumTerms>& TermNames();

struct CostWeights {
  double position{1.0};
  double attitude{0.2};
  double effort{0.05};
  double chattering{0.05};
  double saturation{1.0};
  double settling{0.1};
  double late{1.0};
  std::array<double, kNumTerms> AsArray() const {
    return {position, attitude, effort, chattering, saturation, settling, late};
  }
};

/// Floors of the reference indices, so that a reference that is almost
/// perfect on a scenario does not turn a millimetre into a huge ratio.
struct NormalisationFloors {
  double position{0.02};          ///< sum over axes of IAE [m s] (ISE: this squared [m^2 s])
  double attitude{0.01};          ///< sum over e_R components of IAE [s] (ISE: squared)
  double late_position_m{0.01};   ///< RMS of |e_p| over the second half
  double late_attitude{0.01};     ///< RMS of |e_R| over the second half
};

struct CostSettings {
  TrackingNorm tracking{TrackingNorm::kIae};
  CostWeights weights;
  NormalisationFloors floors;
  Aggregation aggregation{Aggregation::kMean};
  double cvar_alpha{0.75};           ///< CVaR: mean of the worst (1 - alpha) share
  double divergence_penalty{100.0};  ///< a diverged run costs P (2 - t_div / T)
};

/// Raw, dimensional indices of one run from which the terms are formed.
struct RawIndices {
  double position{0.0};         ///< sum_axes IAE (or ISE) of e_p
  double attitude{0.0};         ///< sum over components IAE (or ISE) of e_R
  double moment_isci{0.0};      ///< sum of ISCI of u2..u4 [N^2 m^2 s]
  double thrust_tv{0.0};        ///< chattering index of u1 [N/s]
  double moment_tv{0.0};        ///< sum of chattering of u2..u4 [N m/s]
  double saturation_share{0.0};
  double settling{0.0};         ///< mean over tracked axes of settling time / duration (1 if never)
  double late_position{0.0};    ///< RMS |e_p| over t >= T/2 [m]
  double late_attitude{0.0};    ///< RMS |e_R| over t >= T/2
};

RawIndices RawIndicesOf(const SimulationResult& r, TrackingNorm norm);

struct CostTerms {
  std::array<double, kNumTerms> values{};  ///< normalised, unweighted
};

/// The cost of one run against the reference indices of the same scenario.
/// A diverged run costs divergence_penalty * (2 - t_div / T): finite, larger
/// than any completed run of reasonable gains, and worse the earlier it fails.
double RunCost(const SimulationResult& r, const RawIndices& reference, const CostSettings& settings, CostTerms* terms);

/// Aggregates per-scenario costs in their given order (fixed, so the result
/// does not depend on how the runs were scheduled).
double Aggregate(const std::vector<double>& costs, Aggregation how, double cvar_alpha);

std::string AggregationName(Aggregation a);

}  // namespace quadsmc::tuning
