// UWB two-way-ranging model: tag on the body, N anchors fixed in W.
//
//   range_i = |p_WB + R_WB tag_offset_B_m - p_WA_i| + bias_i + c . Y2(u_T) + n + o,
//   n ~ N(0, noise_variance_m2)                 (eq. 38's measurement noise, 0.018 m^2)
//   o = 0 in line of sight; with probability nlos_probability an NLOS excess
//   path length o > 0 from a Lomax (Pareto II) law: heavy-tailed, positive.
//
// c . Y2(u_T) is the tag antenna's direction-dependent bias (u_T the unit
// vector from the tag to the anchor in B; antenna_anisotropy.h).
// Ranges are clamped at 0. Each range may drop out independently.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "quadsmc/core/estimation/antenna_anisotropy.h"
#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/estimation/true_kinematics.h"

namespace quadsmc::estimation {

/// Largest anchor count of the fixed-size estimator buffers.
inline constexpr int kMaxAnchors = 16;

struct UwbAnchor {
  int id{0};                       ///< integer id as in anchors.yaml / uwb.csv
  Vec3d p_WA{Vec3d::Zero()};       ///< antenna position in W [m]
  double range_bias_m{0.0};        ///< measured = true distance + range_bias_m [m]
};

enum class UwbSchedule {
  kRoundRobin,    ///< one anchor per slot, cycling through the list
  kSimultaneous,  ///< every anchor in every slot (one time stamp)
};

struct UwbSpec {
  double rate_hz{100.0};            ///< slot rate [Hz] (Section 5.2: the UWB runs at 100 Hz)
  UwbSchedule schedule{UwbSchedule::kSimultaneous};
  double noise_variance_m2{0.018};  ///< white range noise [m^2] (eq. 38, E(v v^T))
  double dropout_probability{0.0};  ///< per range
  double nlos_probability{0.0};     ///< per range
  double nlos_scale_m{0.3};         ///< Lomax scale [m]: median excess = scale (2^(1/shape) - 1)
  double nlos_shape{2.0};           ///< Lomax shape alpha (> 0); tail P(o > x) ~ x^-alpha
  Vec3d tag_offset_B_m{Vec3d::Zero()};  ///< tag lever arm from B's origin, in B [m]
  /// The tag antenna's direction-dependent range bias c . Y2(u_T) [m]
  /// (antenna_anisotropy.h); zero: none.
  AnisotropyCoefficients tag_anisotropy_B_m{AnisotropyCoefficients::Zero()};
};

struct UwbRange {
  double t_s{0.0};        ///< [s]
  int anchor_index{0};    ///< index into the model's anchor list
  int anchor_id{0};       ///< the anchor's id
  double range_m{0.0};    ///< [m]
  bool nlos{false};       ///< an NLOS excess was added (ground truth for tests)
};

struct UwbModelState {
  double t_next{0.0};   ///< time of the next slot [s]
  bool started{false};
  int next_anchor{0};   ///< round-robin cursor
  Rng rng{0};
};

/// Stateless (const) UWB model; all memory is in UwbModelState.
class UwbModel {
 public:
  /// Throws std::invalid_argument on an empty or too large anchor list or a bad spec.
  UwbModel(std::vector<UwbAnchor> anchors, const UwbSpec& spec = UwbSpec{});

  UwbModelState InitialState(std::uint64_t seed) const;

  /// Emits the ranges of the slot due at time t (none if the next slot is
  /// later than t) into out, returns how many were written. The first call
  /// opens the first slot. Slots run on a fixed grid t0 + k / rate_hz; calls
  /// that skip several slots emit only the latest one. Allocation-free.
  int Sample(const TrueKinematics& truth, double t, UwbModelState* state, std::span<UwbRange> out) const;

  /// Noise-free, bias-free distance from the tag to anchor i [m].
  double TrueDistance(const TrueKinematics& truth, int anchor_index) const;

  /// The tag antenna's direction-dependent bias for anchor i [m] (0 without a field).
  double TagAnisotropy(const TrueKinematics& truth, int anchor_index) const;

  const std::vector<UwbAnchor>& anchors() const { return anchors_; }
  const UwbSpec& spec() const { return spec_; }
  int num_anchors() const { return static_cast<int>(anchors_.size()); }

 private:
  const std::vector<UwbAnchor> anchors_;
  const UwbSpec spec_;
};

}  // namespace quadsmc::estimation
