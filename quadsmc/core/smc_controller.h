// SMC + SMC cascade of Xia, Cheng, Yao (Sensors 2017), as re-derived in docs/controllers.md.
#pragma once

#include "quadsmc/core/controller_types.h"
#include "quadsmc/core/cpu_dispatch.h"

namespace quadsmc {

/// Outer-loop gains, per world axis (eqs. 7-8 with sat(s/phi) for sgn(s)).
struct SmcOuterGains {
  Vec3d c{Vec3d::Constant(1.35)};    ///< sliding-surface slope [1/s]
  Vec3d k{Vec3d::Constant(1.29)};    ///< proportional reaching gain [1/s]
  Vec3d eta{Vec3d::Constant(4.79)};  ///< switching gain [m/s^2]
  Vec3d phi{Vec3d::Constant(0.1)};   ///< boundary layer [m/s]
  ThrustVectorBound thrust_bound;    ///< on F_d = m A before z_D is formed (off by default)
};

/// Inner-loop gains, per body axis (eqs. 20-22 with sat(s/phi) for sgn(s)).
struct SmcInnerGains {
  Vec3d beta{Vec3d::Constant(10.0)};    ///< sliding-surface slope [1/s]
  Vec3d lambda{Vec3d::Constant(5.0)};   ///< proportional reaching gain [1/s]
  Vec3d gamma{Vec3d::Constant(0.1)};    ///< switching gain [rad/s^2]
  Vec3d phi{Vec3d::Constant(0.1)};      ///< boundary layer [rad/s]
  double epsilon{0.5};                  ///< e_R scale (eq. 20); 0.5 gives Lee's e_R
};

struct SmcGains {
  SmcOuterGains outer;
  SmcInnerGains inner;
};

/// sat(x) = clamp(x, -1, 1), element-wise.
inline Vec3d Sat(const Vec3d& x) { return x.cwiseMax(-1.0).cwiseMin(1.0); }

class SmcController {
 public:
  SmcController(const SmcGains& gains, const NominalModel& model);

  /// Position loop. With e_p = p_d - p, e_v = v_d - v (eq. 6) and s = c e_p + e_v (eq. 7),
  /// the reaching law ds/dt = -k s - eta sat(s/phi) (eq. 8) requires
  ///   A = c e_v + k s + eta sat(s/phi) + a_d + g e3 + K v / m,  F_d = m A,
  /// the thrust T = F_d . R e3 (eq. 10) and z_D = A / |A| (eq. 11); with an active
  /// outer.thrust_bound, A is bounded first (BoundThrustVector).
  /// `with_rates`: also compute the feedforward w_d, dw_d (FeedforwardAttitude);
  /// without, attitude holds R_WD only (zero rates).
  OuterLoopOutput ComputeOuter(const RigidBodyState& x, const FlatReference& ref, bool with_rates = true) const;

  /// Attitude loop. R_e = R_WD^T R_WB (eq. 14), e_w = w - R_e^T w_d (eq. 15),
  /// e_R = epsilon (R_e - R_e^T)^vee (eq. 20), s = beta e_R + e_w (eq. 21), and
  ///   M = w x J w + J (-beta de_R - e_w x (R_e^T w_d) + R_e^T dw_d - lambda s - gamma sat(s/phi))
  /// with de_R = epsilon (tr(R_e) I - R_e^T) e_w (eq. 23): eq. (25) as corrected in docs/errata.md E2.
  /// Inline (with its AVX2 build, quadsmc/core/cpu_dispatch.h), so that a flattened
  /// closed loop keeps the state in registers across it.
  InnerLoopOutput ComputeInner(const RigidBodyState& x, const AttitudeReference& ref) const;

  const SmcGains& gains() const { return gains_; }
  const NominalModel& model() const { return model_; }

 private:
  const SmcGains gains_;
  const NominalModel model_;
};

/// de_R/dt of eq. (23) for the attitude error R_e and e_w.
Vec3d AttitudeErrorRate(const Mat3d& R_e, const Vec3d& e_w, double epsilon);

namespace smc_detail {

// R^T v as three column dot products: Eigen's R.transpose() * v on a 3x3
// goes through packet shuffles that cost more than the products themselves
// (the attitude law forms three of them at every inner step).
[[gnu::always_inline]] inline Vec3d TransposeTimes(const Mat3d& R, const Vec3d& v) {
  return Vec3d(R.col(0).dot(v), R.col(1).dot(v), R.col(2).dot(v));
}

// A^T B for 3x3 matrices, entry by entry as column dot products.
[[gnu::always_inline]] inline Mat3d TransposeTimes(const Mat3d& A, const Mat3d& B) {
  Mat3d P;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) P(i, j) = A.col(i).dot(B.col(j));
  }
  return P;
}

// epsilon (tr(R_e) I - R_e^T) e_w, without forming the matrix.
[[gnu::always_inline]] inline Vec3d ErrorRate(const Mat3d& R_e, const Vec3d& e_w, double epsilon) {
  return epsilon * (R_e.trace() * e_w - TransposeTimes(R_e, e_w));
}

// The attitude law of ComputeInner, once for each build of it.
[[gnu::always_inline]] inline InnerLoopOutput InnerLaw(const SmcInnerGains& g, const Mat3d& J, const RigidBodyState& x,
                                                       const AttitudeReference& ref) {
  const Vec3d& w = x.w_WB_B;
  const Mat3d R_e = TransposeTimes(ref.R_WD, x.R_WB);                                                 // eq. (14)
  const Vec3d w_d_in_B = TransposeTimes(R_e, ref.w_WD_D);                                             // R_e^T w_d
  const Vec3d e_w = w - w_d_in_B;                                                                     // eq. (15)
  const Vec3d e_R = g.epsilon * VeeOfAntisymmetrised(R_e);                                            // eq. (20)
  const Vec3d s = g.beta.cwiseProduct(e_R) + e_w;                                                     // eq. (21)
  const Vec3d de_R = ErrorRate(R_e, e_w, g.epsilon);                                                  // eq. (23)
  const Vec3d reach = -g.lambda.cwiseProduct(s) - g.gamma.cwiseProduct(Sat(s.cwiseQuotient(g.phi)));  // eq. (22)
  const Vec3d dw_required = -g.beta.cwiseProduct(de_R) - e_w.cross(w_d_in_B) + TransposeTimes(R_e, ref.dw_WD_D) + reach;
  InnerLoopOutput out;
  out.moment_B_Nm = w.cross(J * w) + J * dw_required;  // eq. (25), docs/errata.md E2
  out.e_R = e_R;
  out.e_w = e_w;
  out.smc_s_B_radps = s;
  return out;
}

#if QUADSMC_HAS_AVX2_CLONES
// The same law built for AVX2: the same bits (quadsmc/core/cpu_dispatch.h).
QUADSMC_AVX2_CLONE inline InnerLoopOutput InnerLawAvx2(const SmcInnerGains& g, const Mat3d& J, const RigidBodyState& x,
                                                       const AttitudeReference& ref) {
  return InnerLaw(g, J, x, ref);
}
#endif

}  // namespace smc_detail

inline InnerLoopOutput SmcController::ComputeInner(const RigidBodyState& x, const AttitudeReference& ref) const {
#if QUADSMC_HAS_AVX2_CLONES
  if (UseAvx2()) return smc_detail::InnerLawAvx2(gains_.inner, model_.inertia_B_kgm2, x, ref);
#endif
  return smc_detail::InnerLaw(gains_.inner, model_.inertia_B_kgm2, x, ref);
}

}  // namespace quadsmc
