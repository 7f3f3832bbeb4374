// Position of a UWB tag from ranges to known anchors.
//
// Two solvers:
//  - TrilaterateRectangle: the closed form of eq. (39), Xia et al. 2017, for
//    the paper's layout A0 = (0, 0, Z0), A1 = (0, Y0, Z0), A2 = (X0, Y0, Z0),
//    A3 = (X0, 0, Z0). All four anchors share the height Z0, so the sign of
//    Z - Z0 is not observable from ranges: the caller says which side.
//  - Multilaterate: Gauss-Newton least squares for N >= 4 anchors anywhere,
//    with a geometry check (collinear; coplanar = mirror ambiguity unless a
//    prior says which side) and leave-one-out rejection of one bad range.
//
// Both return a status instead of throwing, allocate nothing, and take ranges
// already corrected for any known range bias.
#pragma once

#include <array>
#include <cmath>
#include <span>

#include "quadsmc/core/estimation/uwb_model.h"

namespace quadsmc::estimation {

enum class MultilaterationStatus {
  kOk,
  kOutlierRejected,     ///< solved after dropping one inconsistent range (rejected_anchor)
  kTooFewAnchors,       ///< fewer than 4 usable anchors (or spans of different sizes)
  kCollinearAnchors,    ///< anchors on a line: the position is a circle
  kCoplanarAmbiguous,   ///< anchors in a plane and no usable prior: two mirror solutions
  kNotConverged,        ///< Gauss-Newton did not converge
  kInconsistentRanges,  ///< residuals too large and no single range explains them
};

const char* ToString(MultilaterationStatus status);
inline bool Succeeded(MultilaterationStatus s) {
  return s == MultilaterationStatus::kOk || s == MultilaterationStatus::kOutlierRejected;
}

struct MultilaterationOptions {
  double range_sigma_m{std::sqrt(0.018)};  ///< 1-sigma range noise [m] (eq. 38 default)
  /// A fit is inconsistent when one residual exceeds this many sigmas or the
  /// sum of squared residuals exceeds the 99.9% point of chi2(N - 3) sigma^2.
  double outlier_sigmas{4.0};
  bool reject_one_outlier{true};
  int max_iterations{50};
  double step_tolerance{1e-10};  ///< [m]; also stops when the cost falls by < 1e-12 relative
  /// Anchor spread: the anchors are degenerate along a direction whose RMS
  /// extent is below this fraction of the largest extent.
  double degeneracy_ratio{1e-3};
  /// Optional prior position: initial guess, and the side of the anchor plane
  /// for coplanar anchors (it must lie off the plane by more than
  /// degeneracy_ratio times the anchor extent).
  bool has_prior{false};
  Vec3d prior_p_W{Vec3d::Zero()};
};

struct MultilaterationResult {
  MultilaterationStatus status{MultilaterationStatus::kTooFewAnchors};
  Vec3d p_W{Vec3d::Zero()};                ///< tag position [m]
  Mat3d covariance{Mat3d::Identity()};     ///< range_sigma_m^2 (J^T J)^-1 at the solution [m^2]
  double rms_residual{0.0};                ///< over the used ranges [m]
  int iterations{0};
  int rejected_anchor{-1};                 ///< index of the dropped range, or -1
  int num_used{0};
  /// For coplanar anchors: the mirror solution on the other side of the plane.
  Vec3d mirror_p_W{Vec3d::Zero()};
};

/// General multilateration. p_WA[i] and ranges[i] belong together; at most kMaxAnchors.
MultilaterationResult Multilaterate(std::span<const Vec3d> p_WA, std::span<const double> ranges,
                                    const MultilaterationOptions& options = MultilaterationOptions{});

/// The paper's rectangular layout (eq. 37).
struct RectangleLayout {
  double X0{0.0};  ///< [m], > 0
  double Y0{0.0};  ///< [m], > 0
  double Z0{0.0};  ///< anchor height [m]
  std::array<Vec3d, 4> Anchors() const;
};

/// eq. (39) with the ranges dis0..dis2 (dis3 is the paper's spare, unused):
///   X = (dis1^2 - dis2^2 + X0^2) / (2 X0)
///   Y = (dis0^2 - dis1^2 + Y0^2) / (2 Y0)
///   Z = Z0 -+ sqrt(dis0^2 - X^2 - Y^2)   (minus when tag_below_anchors)
/// Returns kInconsistentRanges (with Z = Z0) when the radicand is negative.
MultilaterationResult TrilaterateRectangle(const RectangleLayout& layout, const std::array<double, 4>& dis,
                                           bool tag_below_anchors);

}  // namespace quadsmc::estimation
