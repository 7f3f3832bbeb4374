// Robust summary statistics of residuals.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace quadsmc::calibration {

/// 1.4826 * MAD estimates a Gaussian sigma (MAD of N(0, s^2) is 0.6745 s).
inline constexpr double kMadToSigma = 1.4826;

struct ResidualStats {
  int n{};
  double median{};        ///< [unit of the residual]
  double robust_sigma{};  ///< 1.4826 * median |e - median|
  double rms{};
};

inline double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  const double hi = *mid;
  const double lo = *std::max_element(v.begin(), mid);
  return 0.5 * (lo + hi);
}

inline ResidualStats Summarise(const std::vector<double>& e) {
  ResidualStats s;
  s.n = static_cast<int>(e.size());
  if (e.empty()) return s;
  s.median = Median(e);
  std::vector<double> dev(e.size());
  double ss = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    dev[i] = std::abs(e[i] - s.median);
    ss += e[i] * e[i];
  }
  s.robust_sigma = kMadToSigma * Median(dev);
  s.rms = std::sqrt(ss / static_cast<double>(e.size()));
  return s;
}

}  // namespace quadsmc::calibration
