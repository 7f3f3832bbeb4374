// Robust summary statistics of residuals, and the robust losses of the solvers.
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

enum class RobustLoss { kNone, kHuber, kCauchy };

/// The robust cost rho(r^2) / 2 of one whitened residual r, as Ceres's
/// HuberLoss(a) (rho(s) = s for s <= a^2, 2 a sqrt(s) - a^2 beyond) and
/// CauchyLoss(a) (rho(s) = a^2 ln(1 + s / a^2)) define it; r^2 / 2 for kNone.
/// Huber beyond a written as a (|r| - a / 2), the same value.
inline double RobustCost(RobustLoss loss, double a, double r) {
  const double abs_r = std::abs(r);
  if (loss == RobustLoss::kHuber) return abs_r <= a ? 0.5 * r * r : a * (abs_r - 0.5 * a);
  if (loss == RobustLoss::kCauchy) return 0.5 * a * a * std::log1p((r * r) / (a * a));
  return 0.5 * r * r;
}

/// A robust loss in square-root form: the residual u = sign(r) sqrt(rho(r^2))
/// whose square is the robust cost (u^2 / 2 = RobustCost), and du/dr.
struct RootResidual {
  double value{};
  double derivative{};  ///< du/dr = rho'(r^2) |r| / sqrt(rho(r^2)); 1 at r = 0
};

/// `r` through the loss in square-root form (see RootResidual). A least-squares
/// solver given u instead of r minimises the same robust cost with the same
/// gradient (u du/dr = rho'(r^2) r); its Gauss-Newton weight of a residual is
/// (du/dr)^2, which is 1 inside the Huber threshold and 1 / (2 |r| / a - 1)
/// beyond it (Ceres's own correction of a residual block with a loss gives rho' = a / |r|).
inline RootResidual RobustRoot(RobustLoss loss, double a, double r) {
  const double s = r * r;
  if (loss == RobustLoss::kNone || s == 0.0 || (loss == RobustLoss::kHuber && s <= a * a)) return {r, 1.0};
  const double rho = 2.0 * RobustCost(loss, a, r);
  const double rho1 = loss == RobustLoss::kHuber ? a / std::sqrt(s) : 1.0 / (1.0 + s / (a * a));
  const double u = std::copysign(std::sqrt(rho), r);
  return {u, rho1 * std::abs(r) / std::sqrt(rho)};
}

}  // namespace quadsmc::calibration
