#include "quadsmc/core/estimation/multilateration.h"

#include <algorithm>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace quadsmc::estimation {

const char* ToString(MultilaterationStatus status) {
  switch (status) {
    case MultilaterationStatus::kOk: return "ok";
    case MultilaterationStatus::kOutlierRejected: return "ok, one outlier rejected";
    case MultilaterationStatus::kTooFewAnchors: return "too few anchors";
    case MultilaterationStatus::kCollinearAnchors: return "anchors are collinear";
    case MultilaterationStatus::kCoplanarAmbiguous: return "anchors are coplanar: mirror ambiguity";
    case MultilaterationStatus::kNotConverged: return "Gauss-Newton did not converge";
    case MultilaterationStatus::kInconsistentRanges: return "ranges are inconsistent";
  }
  return "?";
}

namespace {

enum class Geometry { kGeneral, kCoplanar, kCollinear };

// 99.9% quantiles of chi-square with 1..13 degrees of freedom (standard
// tables; kMaxAnchors - 3 = 13). A consistent fit of N ranges has
// SSR / sigma^2 ~ chi2(N - 3).
constexpr double kChi2_999[] = {10.828, 13.816, 16.266, 18.467, 20.515, 22.458, 24.322,
                                26.124, 27.877, 29.588, 31.264, 32.909, 34.528};
static_assert(sizeof(kChi2_999) / sizeof(double) == kMaxAnchors - 3);

bool Consistent(double ssr, double max_abs_residual, int used, const MultilaterationOptions& opt) {
  const double var = opt.range_sigma_m * opt.range_sigma_m;
  if (max_abs_residual > opt.outlier_sigmas * opt.range_sigma_m) return false;
  return used <= 3 || ssr <= kChi2_999[used - 4] * var;
}

struct Fit {
  MultilaterationStatus status{MultilaterationStatus::kOk};
  Vec3d p{Vec3d::Zero()};
  Vec3d mirror{Vec3d::Zero()};
  Mat3d JtJ{Mat3d::Zero()};
  double ssr{0.0};
  double max_abs_residual{0.0};
  int iterations{0};
  int used{0};
};

// The anchors a fit uses: all of `a` (positions [m], W) and `d` (ranges [m]) except `skip` (-1: none).
struct AnchorSubset {
  std::span<const Vec3d> a;
  std::span<const double> d;
  int skip{-1};

  int size() const { return static_cast<int>(a.size()); }
  bool Used(int i) const { return i != skip; }
  const Vec3d& Anchor(int i) const { return a[static_cast<std::size_t>(i)]; }
  double Range(int i) const { return d[static_cast<std::size_t>(i)]; }
};

// The linearised ranges: subtracting the mean of |p - a_i|^2 = d_i^2 removes |p|^2 and leaves
// 2 (a_i - c)^T p = b_i, with c the centroid; the normal matrix is 4 S, S = sum (a_i - c)(a_i - c)^T.
struct LinearisedRanges {
  int used{0};
  Vec3d c{Vec3d::Zero()};
  Mat3d S{Mat3d::Zero()};
  Vec3d Atb{Vec3d::Zero()};
};

LinearisedRanges Linearise(const AnchorSubset& sub) {
  LinearisedRanges lin;
  double mean_a2 = 0.0;
  double mean_d2 = 0.0;
  for (int i = 0; i < sub.size(); ++i) {
    if (!sub.Used(i)) continue;
    lin.c += sub.Anchor(i);
    mean_a2 += sub.Anchor(i).squaredNorm();
    mean_d2 += sub.Range(i) * sub.Range(i);
    ++lin.used;
  }
  if (lin.used < 4) return lin;
  lin.c /= lin.used;
  mean_a2 /= lin.used;
  mean_d2 /= lin.used;
  for (int i = 0; i < sub.size(); ++i) {
    if (!sub.Used(i)) continue;
    const Vec3d da = sub.Anchor(i) - lin.c;
    lin.S += da * da.transpose();
    const double di = sub.Range(i);
    const double b = sub.Anchor(i).squaredNorm() - mean_a2 - di * di + mean_d2;
    lin.Atb += 2.0 * da * b;
  }
  return lin;
}

// The anchors' shape from the scatter's eigenvalues (ascending), against opt.degeneracy_ratio.
Geometry ClassifyGeometry(const Vec3d& lambda, const MultilaterationOptions& opt) {
  const double ratio2 = opt.degeneracy_ratio * opt.degeneracy_ratio;
  if (lambda(1) <= ratio2 * lambda(2)) return Geometry::kCollinear;
  if (lambda(0) <= ratio2 * lambda(2)) return Geometry::kCoplanar;
  return Geometry::kGeneral;
}

// The start of Gauss-Newton for coplanar anchors: the in-plane part from the rank-2 pseudo-inverse, the height
// from the mean range, on the prior's side of the plane when the prior is off it (*side = +1 / -1), else on the
// + side (*side = 0).
Vec3d CoplanarGuess(const AnchorSubset& sub, const LinearisedRanges& lin,
                    const Eigen::SelfAdjointEigenSolver<Mat3d>& eig, const Vec3d& lambda,
                    const MultilaterationOptions& opt, double* side) {
  const Vec3d normal = eig.eigenvectors().col(0);
  const double extent = std::sqrt(lambda(2) / lin.used);
  if (opt.has_prior) {
    const double h_prior = normal.dot(opt.prior_p_W - lin.c);
    if (std::abs(h_prior) > opt.degeneracy_ratio * extent) *side = h_prior > 0.0 ? 1.0 : -1.0;
  }
  Vec3d in_plane = Vec3d::Zero();
  for (int j = 1; j < 3; ++j) {
    const Vec3d u = eig.eigenvectors().col(j);
    in_plane += u * (u.dot(lin.Atb) / (4.0 * lambda(j)));
  }
  in_plane += normal * normal.dot(lin.c);  // the plane passes through c
  double h2 = 0.0;
  for (int i = 0; i < sub.size(); ++i) {
    if (!sub.Used(i)) continue;
    const double di = sub.Range(i);
    h2 += di * di - (in_plane - sub.Anchor(i)).squaredNorm();
  }
  h2 = std::max(h2 / lin.used, 0.0);
  // Without a side, solve on the + side and report the mirror too.
  return in_plane + (*side < 0.0 ? -1.0 : 1.0) * std::sqrt(h2) * normal;
}

// Sum over the used anchors of r_i^2, r_i = |q - a_i| - d_i.
double SquaredResidualSum(const AnchorSubset& sub, const Vec3d& q) {
  double c2 = 0.0;
  for (int i = 0; i < sub.size(); ++i) {
    if (!sub.Used(i)) continue;
    const double r = (q - sub.Anchor(i)).norm() - sub.Range(i);
    c2 += r * r;
  }
  return c2;
}

// Gauss-Newton on r_i = |p - a_i| - d_i with J_r_p = (p - a_i)^T / |p - a_i|, from *p.
// A tiny Levenberg term keeps the 3x3 solve defined when the tag sits in
// the plane of coplanar anchors (the normal direction is then flat).
// Backtracking halves a step that increases the cost (large residuals, e.g.
// an outlier, make plain Gauss-Newton overshoot); converged when the step
// or the relative cost decrease is negligible. Returns whether it converged; *iterations counts the steps.
bool GaussNewton(const AnchorSubset& sub, const MultilaterationOptions& opt, Vec3d* p, int* iterations) {
  double cost_now = SquaredResidualSum(sub, *p);
  for (*iterations = 1; *iterations <= opt.max_iterations; ++*iterations) {
    Mat3d JtJ = Mat3d::Zero();
    Vec3d Jtr = Vec3d::Zero();
    for (int i = 0; i < sub.size(); ++i) {
      if (!sub.Used(i)) continue;
      const Vec3d diff = *p - sub.Anchor(i);
      const double rho = std::max(diff.norm(), 1e-12);
      const Vec3d J = diff / rho;
      JtJ += J * J.transpose();
      Jtr += J * (rho - sub.Range(i));
    }
    JtJ.diagonal().array() += 1e-12 * JtJ.trace();
    Vec3d step = -JtJ.ldlt().solve(Jtr);
    if (!step.allFinite()) return false;
    double c_new = SquaredResidualSum(sub, *p + step);
    for (int halvings = 0; c_new > cost_now && halvings < 30; ++halvings) {
      step *= 0.5;
      c_new = SquaredResidualSum(sub, *p + step);
    }
    *p += step;
    const bool tiny_step = step.norm() < opt.step_tolerance;
    const bool flat = cost_now - c_new <= 1e-12 * cost_now;
    cost_now = std::min(cost_now, c_new);
    if (tiny_step || flat) return true;
  }
  return false;
}

// The converged fit's normal matrix, sum of squared residuals and largest residual at fit->p.
void FillResiduals(const AnchorSubset& sub, Fit* fit) {
  for (int i = 0; i < sub.size(); ++i) {
    if (!sub.Used(i)) continue;
    const Vec3d diff = fit->p - sub.Anchor(i);
    const double rho = std::max(diff.norm(), 1e-12);
    const Vec3d J = diff / rho;
    fit->JtJ += J * J.transpose();
    const double r = rho - sub.Range(i);
    fit->ssr += r * r;
    fit->max_abs_residual = std::max(fit->max_abs_residual, std::abs(r));
  }
}

// Solves with every anchor except `skip` (-1: none).
Fit SolveSubset(std::span<const Vec3d> a, std::span<const double> d, int skip, const MultilaterationOptions& opt) {
  const AnchorSubset sub{a, d, skip};
  Fit fit;
  const LinearisedRanges lin = Linearise(sub);
  fit.used = lin.used;
  if (fit.used < 4) {
    fit.status = MultilaterationStatus::kTooFewAnchors;
    return fit;
  }
  const Eigen::SelfAdjointEigenSolver<Mat3d> eig(lin.S);  // ascending eigenvalues
  const Vec3d lambda = eig.eigenvalues().cwiseMax(0.0);
  const Geometry geometry = ClassifyGeometry(lambda, opt);
  if (geometry == Geometry::kCollinear) {
    fit.status = MultilaterationStatus::kCollinearAnchors;
    return fit;
  }
  const Vec3d normal = eig.eigenvectors().col(0);
  double side = 0.0;  // +1 / -1: which side of the anchor plane the prior is on
  Vec3d p;
  if (geometry == Geometry::kGeneral) {
    p = (4.0 * lin.S).ldlt().solve(lin.Atb);
    if (opt.has_prior) p = opt.prior_p_W;
  } else {
    p = CoplanarGuess(sub, lin, eig, lambda, opt, &side);
  }
  const bool converged = GaussNewton(sub, opt, &p, &fit.iterations);
  if (!converged || !p.allFinite()) {
    fit.status = MultilaterationStatus::kNotConverged;
    fit.p = p;
    return fit;
  }
  if (geometry == Geometry::kCoplanar) {
    const double h = normal.dot(p - lin.c);
    if (side != 0.0 && h * side < 0.0) p -= 2.0 * h * normal;  // converged to the wrong mirror
    fit.mirror = p - 2.0 * normal.dot(p - lin.c) * normal;
    if (side == 0.0) fit.status = MultilaterationStatus::kCoplanarAmbiguous;
  }
  fit.p = p;
  FillResiduals(sub, &fit);
  return fit;
}

MultilaterationResult ToResult(const Fit& fit, const MultilaterationOptions& opt) {
  MultilaterationResult out;
  out.status = fit.status;
  out.p_W = fit.p;
  out.mirror_p_W = fit.mirror;
  out.iterations = fit.iterations;
  out.num_used = fit.used;
  out.rms_residual = fit.used > 0 ? std::sqrt(fit.ssr / fit.used) : 0.0;
  const Eigen::LDLT<Mat3d> ldlt(fit.JtJ);
  out.covariance = opt.range_sigma_m * opt.range_sigma_m * ldlt.solve(Mat3d::Identity());
  return out;
}

}  // namespace

MultilaterationResult Multilaterate(std::span<const Vec3d> p_WA, std::span<const double> ranges,
                                    const MultilaterationOptions& options) {
  const int n = static_cast<int>(p_WA.size());
  if (n != static_cast<int>(ranges.size()) || n < 4 || n > kMaxAnchors) {
    return MultilaterationResult{};
  }
  const Fit full = SolveSubset(p_WA, ranges, -1, options);
  if (full.status != MultilaterationStatus::kOk) return ToResult(full, options);
  const double threshold = options.outlier_sigmas * options.range_sigma_m;
  // Both tests: one residual above outlier_sigmas, or the sum of squares
  // above its chi-square bound (a large outlier spreads over all residuals).
  if (Consistent(full.ssr, full.max_abs_residual, full.used, options)) return ToResult(full, options);

  // Leave one out: with N - 1 >= 4 ranges left the remaining fit still has
  // redundancy, so an honest subset shows small residuals and the dropped range
  // a large one. With N = 4 every 3-anchor subset fits exactly: undecidable.
  MultilaterationResult inconsistent = ToResult(full, options);
  inconsistent.status = MultilaterationStatus::kInconsistentRanges;
  if (!options.reject_one_outlier || n < 5) return inconsistent;
  int best = -1;
  Fit best_fit;
  for (int j = 0; j < n; ++j) {
    const Fit f = SolveSubset(p_WA, ranges, j, options);
    if (f.status != MultilaterationStatus::kOk || !Consistent(f.ssr, f.max_abs_residual, f.used, options)) continue;
    const double left_out = std::abs((f.p - p_WA[static_cast<std::size_t>(j)]).norm() - ranges[static_cast<std::size_t>(j)]);
    if (left_out <= threshold) continue;
    if (best < 0 || f.ssr < best_fit.ssr) {
      best = j;
      best_fit = f;
    }
  }
  if (best < 0) return inconsistent;
  MultilaterationResult out = ToResult(best_fit, options);
  out.status = MultilaterationStatus::kOutlierRejected;
  out.rejected_anchor = best;
  return out;
}

std::array<Vec3d, 4> RectangleLayout::Anchors() const {
  return {Vec3d(0.0, 0.0, Z0), Vec3d(0.0, Y0, Z0), Vec3d(X0, Y0, Z0), Vec3d(X0, 0.0, Z0)};
}

MultilaterationResult TrilaterateRectangle(const RectangleLayout& layout, const std::array<double, 4>& dis,
                                           bool tag_below_anchors) {
  MultilaterationResult out;
  out.num_used = 3;
  out.iterations = 0;
  const double X0 = layout.X0;
  const double Y0 = layout.Y0;
  // eq. (39): differences of the spheres of eq. (37) cancel X^2, Y^2 and Z.
  const double x = (dis[1] * dis[1] - dis[2] * dis[2] + X0 * X0) / (2.0 * X0);
  const double y = (dis[0] * dis[0] - dis[1] * dis[1] + Y0 * Y0) / (2.0 * Y0);
  const double radicand = dis[0] * dis[0] - x * x - y * y;
  const double h = std::sqrt(std::max(radicand, 0.0));
  out.p_W = Vec3d(x, y, tag_below_anchors ? layout.Z0 - h : layout.Z0 + h);
  out.mirror_p_W = Vec3d(x, y, tag_below_anchors ? layout.Z0 + h : layout.Z0 - h);
  out.status = radicand < 0.0 ? MultilaterationStatus::kInconsistentRanges : MultilaterationStatus::kOk;
  // dis3 is not used by eq. (39); its residual is a free consistency check.
  out.rms_residual = std::abs((out.p_W - layout.Anchors()[3]).norm() - dis[3]);
  return out;
}

}  // namespace quadsmc::estimation
