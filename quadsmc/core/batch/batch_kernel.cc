// The batched closed loop over Highway vectors: one lane per scenario, the
// plant, RK4 (Boost.Odeint with a lane algebra), the SMC+SMC, PD+PD and PID
// cascades, motor limits, actuator dynamics (delay, motor lag) and divergence
// checks written once over the lane type V.
//
// Compiled once per x86 target (foreach_target.h) and chosen at run time. Every
// operation is lane-wise and, where the scalar closed loop has a branch, both
// sides are computed and one is selected per lane, so a lane's result does not
// depend on its neighbours or on the vector width. This file is compiled with
// -ffp-contract=off and uses no fused multiply-add, so each lane performs the
// same IEEE operations on every target (EMU128, SSE4, AVX2, AVX-512).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "quadsmc/core/batch/batch_kernel.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <cmath>
#include <cstddef>

#include <hwy/highway.h>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>

#include "quadsmc/core/batch/batch_lanes.h"

// QUADSMC_BATCH_PROFILE (measurement builds only) keeps the kernel's parts out
// of line so that callgrind can count each one; it changes no arithmetic.
#if defined(QUADSMC_BATCH_PROFILE)
#define QUADSMC_PART HWY_NOINLINE
#define QUADSMC_ALGEBRA_PART HWY_NOINLINE
#else
#define QUADSMC_PART HWY_INLINE
#define QUADSMC_ALGEBRA_PART  // called from odeint's code, which has no target attributes: no always_inline
#endif

HWY_BEFORE_NAMESPACE();
namespace quadsmc::batch_detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using D = hn::ScalableTag<double>;
using V = hn::Vec<D>;
using Mk = hn::Mask<D>;

HWY_INLINE V Ld(const LaneArray& a) { return hn::Load(D(), a.v); }
HWY_INLINE void St(V v, LaneArray* a) { hn::Store(v, D(), a->v); }
HWY_INLINE V Sp(double x) { return hn::Set(D(), x); }
HWY_INLINE Mk Flag(const LaneArray& a) { return hn::Ne(Ld(a), hn::Zero(D())); }
HWY_INLINE V Sel(Mk m, V yes, V no) { return hn::IfThenElse(m, yes, no); }
// std::clamp(x, lo, hi) = x < lo ? lo : (hi < x ? hi : x), NaN kept.
HWY_INLINE V Clamp(V x, V lo, V hi) { return Sel(hn::Lt(x, lo), lo, Sel(hn::Lt(hi, x), hi, x)); }
// std::max(a, b) = a < b ? b : a.
HWY_INLINE V MaxStd(V a, V b) { return Sel(hn::Lt(a, b), b, a); }

struct V3 {
  V x, y, z;
};
// Row-major 3x3.
struct M3 {
  V m[9];
};

HWY_INLINE V3 Ld3(const LaneArray* a) { return {Ld(a[0]), Ld(a[1]), Ld(a[2])}; }
HWY_INLINE void St3(const V3& v, LaneArray* a) {
  St(v.x, &a[0]);
  St(v.y, &a[1]);
  St(v.z, &a[2]);
}
HWY_INLINE M3 Ld9(const LaneArray* a) {
  M3 r;
  for (int i = 0; i < 9; ++i) r.m[i] = Ld(a[i]);
  return r;
}
HWY_INLINE void St9(const M3& r, LaneArray* a) {
  for (int i = 0; i < 9; ++i) St(r.m[i], &a[i]);
}
HWY_INLINE V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
HWY_INLINE V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
HWY_INLINE V3 operator*(const V3& a, const V3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }  // cwise
HWY_INLINE V3 operator/(const V3& a, const V3& b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }
HWY_INLINE V3 Scale(V s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
HWY_INLINE V3 Div(const V3& a, V s) { return {a.x / s, a.y / s, a.z / s}; }
HWY_INLINE V3 Neg(const V3& a) { return {hn::Neg(a.x), hn::Neg(a.y), hn::Neg(a.z)}; }
HWY_INLINE V Dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
HWY_INLINE V3 Cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
HWY_INLINE V3 Sel3(Mk m, const V3& a, const V3& b) { return {Sel(m, a.x, b.x), Sel(m, a.y, b.y), Sel(m, a.z, b.z)}; }
HWY_INLINE M3 Sel9(Mk m, const M3& a, const M3& b) {
  M3 r;
  for (int i = 0; i < 9; ++i) r.m[i] = Sel(m, a.m[i], b.m[i]);
  return r;
}
HWY_INLINE V3 Sat(const V3& a) {
  const V lo = Sp(-1.0), hi = Sp(1.0);
  // Eigen's cwiseMax(-1).cwiseMin(1) as the scalar law writes it.
  const auto one = [&](V x) { return hn::Min(hn::Max(x, lo), hi); };
  return {one(a.x), one(a.y), one(a.z)};
}
// A B, each entry summed over k = 0, 1, 2 in order.
HWY_INLINE M3 Mul(const M3& a, const M3& b) {
  M3 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      r.m[3 * i + j] = a.m[3 * i] * b.m[j] + a.m[3 * i + 1] * b.m[3 + j] + a.m[3 * i + 2] * b.m[6 + j];
  }
  return r;
}
// A^T B.
HWY_INLINE M3 TMul(const M3& a, const M3& b) {
  M3 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.m[3 * i + j] = a.m[i] * b.m[j] + a.m[3 + i] * b.m[3 + j] + a.m[6 + i] * b.m[6 + j];
  }
  return r;
}
HWY_INLINE V3 MulV(const M3& a, const V3& v) {
  return {a.m[0] * v.x + a.m[1] * v.y + a.m[2] * v.z, a.m[3] * v.x + a.m[4] * v.y + a.m[5] * v.z,
          a.m[6] * v.x + a.m[7] * v.y + a.m[8] * v.z};
}
// A^T v.
HWY_INLINE V3 TMulV(const M3& a, const V3& v) {
  return {a.m[0] * v.x + a.m[3] * v.y + a.m[6] * v.z, a.m[1] * v.x + a.m[4] * v.y + a.m[7] * v.z,
          a.m[2] * v.x + a.m[5] * v.y + a.m[8] * v.z};
}
HWY_INLINE V3 VeeAntisym(const M3& a) { return {a.m[7] - a.m[5], a.m[2] - a.m[6], a.m[3] - a.m[1]}; }
HWY_INLINE V3 Col(const M3& a, int c) { return {a.m[c], a.m[3 + c], a.m[6 + c]}; }

// ---------------------------------------------------------------------------
// sin and cos over lanes, for the periodic references.
//
// Our own, so that every target computes the same bits (Highway's contrib math
// fuses multiply-adds where the CPU has FMA, and libm is one call per lane).
// x = q pi/2 + r with q the nearest integer to x 2/pi (the 1.5 2^52 shift rounds
// to nearest, ties to even, with a plain add on every target); r by Cody-Waite
// in three parts, C1 and C2 of 30 significant bits so that q C1 and q C2 are
// exact for |q| < 2^23. On |r| <= pi/4 the Taylor series to degree 17 (sin) and
// 16 (cos) leave a truncation below 1e-19, so the result is within a few ulp
// of the exact value. The low bits of the shifted sum are q mod 4, the quadrant.
HWY_INLINE void SinCos(V x, V* sin_x, V* cos_x) {
  const hn::RebindToUnsigned<D> du;
  const V shift = Sp(6755399441055744.0);  // 1.5 2^52
  const V shifted = x * Sp(0.6366197723675814) + shift;
  const V q = shifted - shift;
  const V r = ((x - q * Sp(1.570796325802803)) - q * Sp(9.920935791635221e-10)) - q * Sp(5.170182981794105e-19);
  const V z = r * r;
  V ps = Sp(2.8114572543455206e-15);  // 1/17!, then 1/15!, ... down to 1/3! with alternating signs
  ps = ps * z + Sp(-7.647163731819816e-13);
  ps = ps * z + Sp(1.6059043836821613e-10);
  ps = ps * z + Sp(-2.505210838544172e-08);
  ps = ps * z + Sp(2.7557319223985893e-06);
  ps = ps * z + Sp(-0.0001984126984126984);
  ps = ps * z + Sp(0.008333333333333333);
  ps = ps * z + Sp(-0.16666666666666666);
  const V s = r + (r * z) * ps;
  V pc = Sp(4.779477332387385e-14);  // 1/16!, ... down to 1/4!
  pc = pc * z + Sp(-1.1470745597729725e-11);
  pc = pc * z + Sp(2.08767569878681e-09);
  pc = pc * z + Sp(-2.755731922398589e-07);
  pc = pc * z + Sp(2.48015873015873e-05);
  pc = pc * z + Sp(-0.001388888888888889);
  pc = pc * z + Sp(0.041666666666666664);
  const V c = (Sp(1.0) - Sp(0.5) * z) + (z * z) * pc;
  const auto bits = hn::BitCast(du, shifted);
  const Mk odd = hn::RebindMask(D(), hn::TestBit(bits, hn::Set(du, 1)));
  const Mk half = hn::RebindMask(D(), hn::TestBit(bits, hn::Set(du, 2)));
  // Quadrant 0: (s, c), 1: (c, -s), 2: (-s, -c), 3: (-c, s).
  const V a = Sel(odd, c, s), b = Sel(odd, s, c);
  *sin_x = Sel(half, hn::Neg(a), a);
  *cos_x = Sel(hn::Xor(odd, half), hn::Neg(b), b);
}

// The phase of the periodic references between outer steps, as InnerRatePositions
// advances it in the scalar loop: cos and sin of w t0 at the last outer step, and
// a table of cos and sin of w j dt for j < outer_every, so that an inner step costs
// one angle addition instead of a sine and a cosine.
inline constexpr int kPhaseTable = 64;  // longer outer periods evaluate sin and cos at every step
struct PhaseLanes {
  bool table{false};
  LaneArray cos0, sin0;
  LaneArray cos_j[kPhaseTable], sin_j[kPhaseTable];
};

HWY_INLINE void InitPhase(const ChunkParams& p, PhaseLanes* ph) {
  ph->table = p.outer_every <= kPhaseTable;
  if (!ph->table) return;
  const V w = Ld(p.ref_omega_radps);
  for (int j = 0; j < p.outer_every; ++j) {
    V s, c;
    SinCos(w * Sp(static_cast<double>(j) * p.dt_s), &s, &c);
    St(c, &ph->cos_j[j]);
    St(s, &ph->sin_j[j]);
  }
}

// Helix and vertical-circle references of the analytic lanes at t = k dt, j = k mod
// outer_every: the position always, the derivatives and the yaw at outer steps (the
// same expressions as Trajectory::Evaluate, with this file's sin and cos).
QUADSMC_PART void AnalyticReferences(const ChunkParams& p, double t, bool outer, int j, PhaseLanes* ph,
                                     ReferenceLanes* out) {
  const V vt = Sp(t);
  const V w = Ld(p.ref_omega_radps), radius = Ld(p.ref_radius_m);
  V s, c;
  if (outer || !ph->table) {
    SinCos(w * vt, &s, &c);
    St(c, &ph->cos0);
    St(s, &ph->sin0);
  } else {
    // cos(a + b) = cos a cos b - sin a sin b, sin(a + b) = sin a cos b + cos a sin b.
    const V c0 = Ld(ph->cos0), s0 = Ld(ph->sin0), cj = Ld(ph->cos_j[j]), sj = Ld(ph->sin_j[j]);
    c = c0 * cj - s0 * sj;
    s = s0 * cj + c0 * sj;
  }
  const V3 u = Ld3(p.ref_u), v = Ld3(p.ref_v);
  const V3 cu_sv = Scale(c, u) + Scale(s, v);
  St3((Ld3(p.ref_p0) + Scale(vt, Ld3(p.ref_lin))) + Scale(radius, cu_sv), out->p);
  if (!outer) return;
  const V rw = radius * w, rw2 = rw * w, rw3 = rw2 * w, rw4 = rw3 * w;
  St3(Ld3(p.ref_lin) + Scale(rw, Scale(hn::Neg(s), u) + Scale(c, v)), out->v);
  St3(Scale(hn::Neg(rw2), cu_sv), out->a);
  St3(Scale(rw3, Scale(s, u) - Scale(c, v)), out->j);
  St3(Scale(rw4, cu_sv), out->s);
  const V yaw_rate = Ld(p.ref_yaw_rate_radps);
  const V yaw = Ld(p.ref_yaw0_rad) + yaw_rate * vt;
  St(yaw, &out->yaw);
  St(yaw_rate, &out->yaw_rate);
  St(hn::Zero(D()), &out->yaw_acc);
  V sy, cy;
  SinCos(yaw, &sy, &cy);
  St(cy, &out->cos_yaw);
  St(sy, &out->sin_yaw);
}

// ---------------------------------------------------------------------------
// Odeint over the lane state: 18 rows of one double per lane.

struct LaneState {
  LaneArray x[18];
};

// scale_sum operations with double coefficients; terms with an exactly zero
// coefficient are left out as the scalar closed loop's operations do.
struct LaneOperations {
  template <class F1 = double, class F2 = F1>
  struct scale_sum2 {
    const double a1, a2;
    scale_sum2(F1 x1, F2 x2) : a1(x1), a2(x2) {}
    HWY_INLINE V Apply(V t2, V t3) const { return Sp(a1) * t2 + Sp(a2) * t3; }
  };
  template <class F1 = double, class F2 = F1, class F3 = F2>
  struct scale_sum3 {
    const double a1, a2, a3;
    scale_sum3(F1 x1, F2 x2, F3 x3) : a1(x1), a2(x2), a3(x3) {}
    HWY_INLINE V Apply(V t2, V t3, V t4) const {
      V acc = Sp(a1) * t2;
      if (a2 != 0.0) acc = acc + Sp(a2) * t3;
      return acc + Sp(a3) * t4;
    }
  };
  template <class F1 = double, class F2 = F1, class F3 = F2, class F4 = F3>
  struct scale_sum4 {
    const double a1, a2, a3, a4;
    scale_sum4(F1 x1, F2 x2, F3 x3, F4 x4) : a1(x1), a2(x2), a3(x3), a4(x4) {}
    HWY_INLINE V Apply(V t2, V t3, V t4, V t5) const {
      V acc = Sp(a1) * t2;
      if (a2 != 0.0) acc = acc + Sp(a2) * t3;
      if (a3 != 0.0) acc = acc + Sp(a3) * t4;
      return acc + Sp(a4) * t5;
    }
  };
  template <class F1 = double, class F2 = F1, class F3 = F2, class F4 = F3, class F5 = F4>
  struct scale_sum5 {
    const double a1, a2, a3, a4, a5;
    scale_sum5(F1 x1, F2 x2, F3 x3, F4 x4, F5 x5) : a1(x1), a2(x2), a3(x3), a4(x4), a5(x5) {}
    HWY_INLINE V Apply(V t2, V t3, V t4, V t5, V t6) const {
      return Sp(a1) * t2 + Sp(a2) * t3 + Sp(a3) * t4 + Sp(a4) * t5 + Sp(a5) * t6;
    }
  };
};

// The algebra: the whole lane state per call, one vector per row. The stages of
// runge_kutta4 lead with the coefficient 1 (the state itself) and pass exact
// zeros for the tableau's empty entries; those patterns are tested once per
// call and their rows computed without the product by 1 and without the zero
// terms. 1 * x is x and the zero terms are left out by the operations anyway,
// so these paths give the same bits as op.Apply.
struct LaneAlgebra {
  template <class Op>
  QUADSMC_ALGEBRA_PART static void for_each3(LaneState& s1, const LaneState& s2, const LaneState& s3, Op op) {
    if (op.a1 == 1.0) {
      const V c = Sp(op.a2);
#pragma GCC unroll 18
      for (int i = 0; i < 18; ++i) St(Ld(s2.x[i]) + c * Ld(s3.x[i]), &s1.x[i]);
      return;
    }
#pragma GCC unroll 18
    for (int i = 0; i < 18; ++i) St(op.Apply(Ld(s2.x[i]), Ld(s3.x[i])), &s1.x[i]);
  }
  template <class Op>
  QUADSMC_ALGEBRA_PART static void for_each4(LaneState& s1, const LaneState& s2, const LaneState& s3,
                                             const LaneState& s4, Op op) {
    if (op.a1 == 1.0 && op.a2 == 0.0) {
      const V c = Sp(op.a3);
#pragma GCC unroll 18
      for (int i = 0; i < 18; ++i) St(Ld(s2.x[i]) + c * Ld(s4.x[i]), &s1.x[i]);
      return;
    }
#pragma GCC unroll 18
    for (int i = 0; i < 18; ++i) St(op.Apply(Ld(s2.x[i]), Ld(s3.x[i]), Ld(s4.x[i])), &s1.x[i]);
  }
  template <class Op>
  QUADSMC_ALGEBRA_PART static void for_each5(LaneState& s1, const LaneState& s2, const LaneState& s3,
                                             const LaneState& s4, const LaneState& s5, Op op) {
    if (op.a1 == 1.0 && op.a2 == 0.0 && op.a3 == 0.0) {
      const V c = Sp(op.a4);
#pragma GCC unroll 18
      for (int i = 0; i < 18; ++i) St(Ld(s2.x[i]) + c * Ld(s5.x[i]), &s1.x[i]);
      return;
    }
#pragma GCC unroll 18
    for (int i = 0; i < 18; ++i) St(op.Apply(Ld(s2.x[i]), Ld(s3.x[i]), Ld(s4.x[i]), Ld(s5.x[i])), &s1.x[i]);
  }
  template <class Op>
  QUADSMC_ALGEBRA_PART static void for_each6(LaneState& s1, const LaneState& s2, const LaneState& s3,
                                             const LaneState& s4, const LaneState& s5, const LaneState& s6, Op op) {
    if (op.a1 == 1.0) {
      const V c2 = Sp(op.a2), c3 = Sp(op.a3), c4 = Sp(op.a4), c5 = Sp(op.a5);
#pragma GCC unroll 18
      for (int i = 0; i < 18; ++i) {
        St(Ld(s2.x[i]) + c2 * Ld(s3.x[i]) + c3 * Ld(s4.x[i]) + c4 * Ld(s5.x[i]) + c5 * Ld(s6.x[i]), &s1.x[i]);
      }
      return;
    }
#pragma GCC unroll 18
    for (int i = 0; i < 18; ++i) {
      St(op.Apply(Ld(s2.x[i]), Ld(s3.x[i]), Ld(s4.x[i]), Ld(s5.x[i]), Ld(s6.x[i])), &s1.x[i]);
    }
  }
};

// Inputs held over a plant step.
struct InputLanes {
  LaneArray thrust_N, moment_B_Nm[3], force_W_N[3], torque_B_Nm[3];
};

// M v for an inertia (or its inverse) M, row-major over lanes: the diagonal products alone unless
// `full` (some lane's M has an off-diagonal entry). The full product adds exact zeros to the
// diagonal one, which change no bit but the sign of a zero sum.
HWY_INLINE V3 InertiaTimes(const LaneArray M[9], bool full, const V3& v) {
  if (full) return MulV(Ld9(M), v);
  return {Ld(M[0]) * v.x, Ld(M[4]) * v.y, Ld(M[8]) * v.z};
}

// The rotor drag -R D R^T v / m added to dv/dt, in the operation order of
// QuadrotorPlant::RotorDragAcceleration (lanes with D = 0 add an exact zero).
HWY_INLINE void AddRotorDrag(const PlantLanes& pl, const M3& R, const LaneState& xs, LaneState& dx) {
  const V3 v{Ld(xs.x[3]), Ld(xs.x[4]), Ld(xs.x[5])};
  const V3 f_B = Ld3(pl.rotor_drag) * TMulV(R, v);
  const V3 a_W = Scale(Ld(pl.inv_mass), MulV(R, f_B));
  St(Ld(dx.x[3]) - a_W.x, &dx.x[3]);
  St(Ld(dx.x[4]) - a_W.y, &dx.x[4]);
  St(Ld(dx.x[5]) - a_W.z, &dx.x[5]);
}

// eqs. (1)-(3) in the operation order of QuadrotorPlant::DerivativesFast with
// external terms and a full inertia (an exactly zero term changes no bit).
HWY_INLINE void Derivatives(const PlantLanes& pl, const InputLanes& in, const LaneState& xs, LaneState& dx) {
  const V inv_m = Ld(pl.inv_mass);
  const V T = Ld(in.thrust_N);
  const M3 R = Ld9(&xs.x[6]);
  const V w0 = Ld(xs.x[15]), w1 = Ld(xs.x[16]), w2 = Ld(xs.x[17]);
  for (int i = 0; i < 3; ++i) {
    St(Ld(xs.x[3 + i]), &dx.x[i]);
    V a = (T * R.m[3 * i + 2] - Ld(pl.drag[i]) * Ld(xs.x[3 + i]) + Ld(in.force_W_N[i])) * inv_m;
    if (i == 2) a = a - Ld(pl.gravity_mps2);
    St(a, &dx.x[3 + i]);
  }
  if (pl.any_rotor_drag) AddRotorDrag(pl, R, xs, dx);
  for (int r = 0; r < 3; ++r) {
    const V r0 = R.m[3 * r], r1 = R.m[3 * r + 1], r2 = R.m[3 * r + 2];
    St(r1 * w2 - r2 * w1, &dx.x[6 + 3 * r]);
    St(r2 * w0 - r0 * w2, &dx.x[7 + 3 * r]);
    St(r0 * w1 - r1 * w0, &dx.x[8 + 3 * r]);
  }
  const V3 w{w0, w1, w2};
  const V3 Jw = InertiaTimes(pl.inertia, pl.any_full_inertia, w);
  const V m0 = Ld(in.moment_B_Nm[0]) + Ld(in.torque_B_Nm[0]);
  const V m1 = Ld(in.moment_B_Nm[1]) + Ld(in.torque_B_Nm[1]);
  const V m2 = Ld(in.moment_B_Nm[2]) + Ld(in.torque_B_Nm[2]);
  const V3 t{m0 - (w1 * Jw.z - w2 * Jw.y), m1 - (w2 * Jw.x - w0 * Jw.z), m2 - (w0 * Jw.y - w1 * Jw.x)};
  St3(InertiaTimes(pl.inertia_inv, pl.any_full_inertia, t), &dx.x[15]);
}

// The right-hand side RK4 calls (a part of its own for the profile build).
QUADSMC_PART void PlantRhs(const PlantLanes& pl, const InputLanes& in, const LaneState& xs, LaneState& dx) {
  Derivatives(pl, in, xs, dx);
}

// ---------------------------------------------------------------------------
// The cascade.

struct CascadeLanes {
  LaneArray R_held[9], w_held[3], dw_held[3];  // attitude reference from the last outer step
  LaneArray force_W_N[3], smc_s_outer[3];
  LaneArray R_WD_prev[9], w_filt[3], dw_filt[3];  // rate differentiator
  LaneArray i_x[3], i_R[3];                       // PID integrals (PidIntegralState)
};

// DesiredRotation with both branches of each test computed and selected.
HWY_INLINE M3 DesiredRotation(const V3& A, V cy, V sy, const V3& fallback_z) {
  const V zero = hn::Zero(D());
  const V n = hn::Sqrt(Dot(A, A));
  const V3 z_fb = Div(fallback_z, hn::Sqrt(Dot(fallback_z, fallback_z)));
  const V3 z = Sel3(hn::Gt(n, Sp(1e-9)), Div(A, n), z_fb);
  const V3 xf{cy, sy, zero};
  const V3 y_raw = Cross(z, xf);
  const V ny = hn::Sqrt(Dot(y_raw, y_raw));
  const V3 y1 = Div(y_raw, ny);
  const V3 x1 = Cross(y1, z);
  const V3 yf{hn::Neg(sy), cy, zero};
  const V3 x_raw = Cross(yf, z);
  const V3 x2 = Div(x_raw, hn::Sqrt(Dot(x_raw, x_raw)));
  const V3 y2 = Cross(z, x2);
  const Mk generic = hn::Gt(ny, Sp(1e-6));
  const V3 cx = Sel3(generic, x1, x2), cyv = Sel3(generic, y1, y2);
  M3 R;
  R.m[0] = cx.x, R.m[3] = cx.y, R.m[6] = cx.z;
  R.m[1] = cyv.x, R.m[4] = cyv.y, R.m[7] = cyv.z;
  R.m[2] = z.x, R.m[5] = z.y, R.m[8] = z.z;
  return R;
}

// BoundThrustVector with both branches of each test computed and selected: the
// tilt cone (keeping A_z; zero where A_z <= 0), then the length. Lanes without a
// bound (tilt_bounded 0, max_accel +inf) keep A unchanged.
HWY_INLINE V3 BoundThrustVector(const ChunkParams& p, const V3& A_in) {
  const V zero = hn::Zero(D());
  const Mk tilt_on = Flag(p.tilt_bounded);
  const V h = hn::Sqrt(A_in.x * A_in.x + A_in.y * A_in.y);
  const V h_max = A_in.z * Ld(p.tan_max_tilt);
  const V tilt_scale = h_max / h;
  const Mk tilt_acts = hn::And(tilt_on, hn::Gt(h, h_max));
  V3 A{Sel(tilt_acts, A_in.x * tilt_scale, A_in.x), Sel(tilt_acts, A_in.y * tilt_scale, A_in.y), A_in.z};
  A = Sel3(hn::And(tilt_on, hn::Not(hn::Gt(A_in.z, zero))), V3{zero, zero, zero}, A);
  const V a_max = Ld(p.max_accel_mps2);
  const V n = hn::Sqrt(Dot(A, A));
  return Sel3(hn::Gt(n, a_max), Scale(a_max / n, A), A);
}

// Position loop (SmcController / PdController ComputeOuter): force and R_WD.
HWY_INLINE void OuterLaw(const ChunkParams& p, const ReferenceLanes& ref, const LaneState& xs,
                         const CascadeLanes& memory, V3* force, V3* s_out, M3* R_WD) {
  const V3 pos = Ld3(&xs.x[0]);
  const V3 vel = Ld3(&xs.x[3]);
  const V3 rp = Ld3(ref.p), rv = Ld3(ref.v), ra = Ld3(ref.a);
  const V3 Kom = Ld3(p.drag_over_mass);
  const V m = Ld(p.mass_kg);
  V3 A;
  if (p.law == LawKind::kSmc) {
    const V3 c = Ld3(&p.gain[0]), k = Ld3(&p.gain[3]), eta = Ld3(&p.gain[6]), phi = Ld3(&p.gain[9]);
    const V3 e_p = rp - pos;                                    // eq. (6)
    const V3 e_v = rv - vel;                                    // eq. (6)
    const V3 s = c * e_p + e_v;                                 // eq. (7)
    A = c * e_v + k * s + eta * Sat(s / phi) + ra + Kom * vel;  // eq. (8)
    *s_out = s;
  } else if (p.law == LawKind::kPd) {
    const V3 kp = Ld3(&p.gain[0]), kd = Ld3(&p.gain[3]);
    const V3 e_x = pos - rp;
    const V3 e_v = vel - rv;
    A = Neg(kp) * e_x - kd * e_v + ra + Kom * vel;
    *s_out = V3{hn::Zero(D()), hn::Zero(D()), hn::Zero(D())};  // no sliding surface
  } else {  // PidController::ComputeOuter: the PD's with the position integral
    const V3 kp = Ld3(&p.gain[0]), kd = Ld3(&p.gain[3]), ki = Ld3(&p.gain[12]);
    const V3 e_x = pos - rp;
    const V3 e_v = vel - rv;
    A = Neg(kp) * e_x - kd * e_v - ki * Ld3(memory.i_x) + ra + Kom * vel;
    *s_out = V3{hn::Zero(D()), hn::Zero(D()), hn::Zero(D())};  // no sliding surface
  }
  A.z = A.z + Ld(p.gravity_mps2);
  A = BoundThrustVector(p, A);
  *force = Scale(m, A);
  const M3 R = Ld9(&xs.x[6]);
  *R_WD = DesiredRotation(A, Ld(ref.cos_yaw), Ld(ref.sin_yaw), Col(R, 2));
}

// BoundedIntegralStep: i + dt e clamped per axis to |k i| <= limit; 0 where k is not > 0.
HWY_INLINE V3 BoundedIntegral(const V3& i, const V3& e, V dt, const V3& k, const V3& limit) {
  const V zero = hn::Zero(D());
  const auto one = [&](V ia, V ea, V ka, V la) {
    const V bound = la / ka;
    return Sel(hn::Gt(ka, zero), Clamp(ia + dt * ea, hn::Neg(bound), bound), zero);
  };
  return {one(i.x, e.x, k.x, limit.x), one(i.y, e.y, k.y, limit.y), one(i.z, e.z, k.z, limit.z)};
}

// PidController::Integrate after the outer step (forward Euler over one outer
// period, e_R against the R_WD just held); attitude-only lanes hold their integrals.
HWY_INLINE void IntegratePid(const ChunkParams& p, const ReferenceLanes& ref, const LaneState& xs, Mk att_only,
                             CascadeLanes* c) {
  const V dt = Sp(p.outer_period_s);
  const V3 e_x = Ld3(&xs.x[0]) - Ld3(ref.p);
  const V3 e_R = Scale(Sp(0.5), VeeAntisym(TMul(Ld9(c->R_held), Ld9(&xs.x[6]))));
  const V3 i_x = Ld3(c->i_x), i_R = Ld3(c->i_R);
  St3(Sel3(att_only, i_x, BoundedIntegral(i_x, e_x, dt, Ld3(&p.gain[12]), Ld3(&p.gain[15]))), c->i_x);
  St3(Sel3(att_only, i_R, BoundedIntegral(i_R, e_R, dt, Ld3(&p.gain[18]), Ld3(&p.gain[21]))), c->i_R);
}

// LogSO3 (quadsmc/core/so3.cc) over lanes for the small rotations of one outer
// period: with v = (R - R^T)^vee / 2 = sin(theta) n and cos(theta) > 0,
// log R = (asin(s) / s) v, s = |v|, and asin(s) / s = sum_n C(2n, n) s^2n / (4^n (2n + 1)),
// here to n = 12: for s^2 < 0.04 (theta < 0.2 rad) the omitted terms are below 4e-21,
// so the result is that of the scalar atan2 path within a few ulp, with no
// square root, division or libm call. Other lanes go through LogSO3 lane by lane.
QUADSMC_PART V3 LogSO3(const M3& R, std::size_t lanes) {
  const V cos_theta = Clamp((R.m[0] + R.m[4] + R.m[8] - Sp(1.0)) * Sp(0.5), Sp(-1.0), Sp(1.0));
  const V3 v = Scale(Sp(0.5), VeeAntisym(R));
  const V z = Dot(v, v);
  const Mk series = hn::And(hn::Gt(cos_theta, hn::Zero(D())), hn::Lt(z, Sp(0.04)));
  V f = Sp(0.006447210311889649);
  f = f * z + Sp(0.0073125258735988454);
  f = f * z + Sp(0.008390335809616815);
  f = f * z + Sp(0.009761609529194078);
  f = f * z + Sp(0.011551800896139705);
  f = f * z + Sp(0.01396484375);
  f = f * z + Sp(0.017352764423076924);
  f = f * z + Sp(0.022372159090909092);
  f = f * z + Sp(0.030381944444444444);
  f = f * z + Sp(0.044642857142857144);
  f = f * z + Sp(0.075);
  f = f * z + Sp(0.16666666666666666);
  f = f * z + Sp(1.0);
  V3 out = Scale(f, v);
  if (!hn::AllTrue(D(), series)) {
    LaneArray rel[9]{}, log_rel[3]{};
    St9(R, rel);
    LogSO3Lanes(rel, lanes, log_rel);
    out = Sel3(series, out, Ld3(log_rel));
  }
  return out;
}

// CascadeController::OuterStep (and AttitudeOnlyStep on attitude-only lanes).
void OuterStep(const ChunkParams& p, const ReferenceLanes& ref, const LaneState& xs, bool first, CascadeLanes* c) {
  V3 force, s;
  M3 R_WD;
  OuterLaw(p, ref, xs, *c, &force, &s, &R_WD);
  // Feedforward rates re-expressed in D (ReexpressRates); used on the first
  // step of numerical lanes (to seed the differentiator) and on every step of feedforward ones.
  const M3 ffR = Ld9(ref.ff_R);
  const M3 R_DF = TMul(R_WD, ffR);
  const V3 w_ff = MulV(R_DF, Ld3(ref.ff_w));
  const V3 dw_ff = MulV(R_DF, Ld3(ref.ff_dw));
  const Mk numerical = Flag(p.numerical_rates);
  V3 w_held, dw_held;
  if (first) {
    // Initialize + the held Update: the reference's own rates, R_WD_prev = R_WD.
    St3(w_ff, c->w_filt);
    St3(dw_ff, c->dw_filt);
    w_held = w_ff;
    dw_held = dw_ff;
  } else {
    const M3 R_WD_prev = Ld9(c->R_WD_prev);
    const V3 log_rel = LogSO3(TMul(R_WD_prev, R_WD), p.lanes);
    const V T = Sp(p.outer_period_s);
    const V alpha = Ld(p.alpha);
    const V3 w_raw = Div(log_rel, T);
    const V3 w_prev = Ld3(c->w_filt);
    const V3 w = w_prev + Scale(alpha, w_raw - w_prev);
    const V3 dw_prev = Ld3(c->dw_filt);
    const V3 dw = dw_prev + Scale(alpha, Div(w - w_prev, T) - dw_prev);
    St3(w, c->w_filt);
    St3(dw, c->dw_filt);
    w_held = Sel3(numerical, w, w_ff);
    dw_held = Sel3(numerical, dw, dw_ff);
  }
  St9(R_WD, c->R_WD_prev);
  // Attitude-only lanes: no position loop, the reference attitude as given.
  const Mk att_only = Flag(p.attitude_only);
  const V3 zero3{hn::Zero(D()), hn::Zero(D()), hn::Zero(D())};
  St3(Sel3(att_only, zero3, force), c->force_W_N);
  St3(Sel3(att_only, zero3, s), c->smc_s_outer);
  St9(Sel9(att_only, Ld9(ref.att_R), R_WD), c->R_held);
  St3(Sel3(att_only, Ld3(ref.att_w), w_held), c->w_held);
  St3(Sel3(att_only, Ld3(ref.att_dw), dw_held), c->dw_held);
  if (p.law == LawKind::kPid) IntegratePid(p, ref, xs, att_only, c);
}

// ExpSO3 in the scalar ExpSO3's operations (quadsmc/core/so3.h): the series
// below 0.05 rad as products with the reciprocals, and I + a K + b K^2 written out
// through K^2 = phi phi^T - theta^2 I (no 3x3 product, no division); large angles
// lane by lane through libm.
QUADSMC_PART M3 ExpSO3(const V3& phi, std::size_t lanes) {
  const V t2 = Dot(phi, phi);
  const V one = Sp(1.0);
  V a = one - t2 * Sp(1.0 / 6) * (one - t2 * Sp(1.0 / 20) * (one - t2 * Sp(1.0 / 42) * (one - t2 * Sp(1.0 / 72))));
  V b = Sp(0.5) *
        (one - t2 * Sp(1.0 / 12) * (one - t2 * Sp(1.0 / 30) * (one - t2 * Sp(1.0 / 56) * (one - t2 * Sp(1.0 / 90)))));
  const Mk large = hn::Ge(t2, Sp(0.0025));
  if (!hn::AllFalse(D(), large)) {
    LaneArray t2a{}, aa{}, ba{};
    St(t2, &t2a);
    St(a, &aa);
    St(b, &ba);
    for (std::size_t l = 0; l < lanes; ++l) {
      if (!(t2a.v[l] < 0.0025)) {
        const double theta = std::sqrt(t2a.v[l]);
        aa.v[l] = std::sin(theta) / theta;
        ba.v[l] = (1.0 - std::cos(theta)) / t2a.v[l];
      }
    }
    a = Ld(aa);
    b = Ld(ba);
  }
  const V x = phi.x, y = phi.y, z = phi.z;
  const V bxy = b * x * y, bxz = b * x * z, byz = b * y * z;
  const V ax = a * x, ay = a * y, az = a * z;
  M3 E;
  E.m[0] = one - b * (y * y + z * z), E.m[1] = bxy - az, E.m[2] = bxz + ay;
  E.m[3] = bxy + az, E.m[4] = one - b * (x * x + z * z), E.m[5] = byz - ax;
  E.m[6] = bxz - ay, E.m[7] = byz + ax, E.m[8] = one - b * (x * x + y * y);
  return E;
}

struct InnerOut {
  V3 moment, e_R;
};

// CascadeController::InnerStep with the law's ComputeInner; tau = t - t_outer.
QUADSMC_PART InnerOut InnerStep(const ChunkParams& p, const CascadeLanes& c, const LaneState& xs, double tau) {
  M3 R_WD = Ld9(c.R_held);
  V3 w_d = Ld3(c.w_held);
  const V3 dw_d = Ld3(c.dw_held);
  const Mk propagate = Flag(p.propagate);
  if (tau > 0.0 && !hn::AllFalse(D(), propagate)) {  // a chunk that holds R_WD skips the exponential
    const V vt = Sp(tau);
    const V3 phi = Scale(vt, w_d) + Scale(vt, Scale(vt, Scale(Sp(0.5), dw_d)));
    const M3 R_prop = Mul(R_WD, ExpSO3(phi, p.lanes));
    R_WD = Sel9(propagate, R_prop, R_WD);
    w_d = Sel3(propagate, w_d + Scale(vt, dw_d), w_d);
  }
  const M3 R = Ld9(&xs.x[6]);
  const V3 w = Ld3(&xs.x[15]);
  const M3 R_e = TMul(R_WD, R);  // eq. (14)
  InnerOut out;
  if (p.law == LawKind::kSmc) {
    const V3 beta = Ld3(&p.gain[12]), lambda = Ld3(&p.gain[15]), gamma = Ld3(&p.gain[18]), phi = Ld3(&p.gain[21]);
    const V eps = Ld(p.epsilon);
    const V3 w_d_in_B = TMulV(R_e, w_d);
    const V3 e_w = w - w_d_in_B;                 // eq. (15)
    const V3 e_R = Scale(eps, VeeAntisym(R_e));  // eq. (20)
    const V3 s = beta * e_R + e_w;               // eq. (21)
    const V tr = R_e.m[0] + R_e.m[4] + R_e.m[8];
    const V3 de_R = Scale(eps, Scale(tr, e_w) - TMulV(R_e, e_w));  // eq. (23)
    const V3 reach = Neg(lambda) * s - gamma * Sat(s / phi);       // eq. (22)
    const V3 dw_req = Neg(beta) * de_R - Cross(e_w, w_d_in_B) + TMulV(R_e, dw_d) + reach;
    out.moment = Cross(w, InertiaTimes(p.inertia, p.full_nominal_inertia, w)) +
                 InertiaTimes(p.inertia, p.full_nominal_inertia, dw_req);  // eq. (25) as corrected
    out.e_R = e_R;
  } else {
    const V3 kR = Ld3(&p.gain[6]), kw = Ld3(&p.gain[9]);
    const V3 e_R = Scale(Sp(0.5), VeeAntisym(R_e));
    const V3 w_WD_B = TMulV(R_e, w_d);
    const V3 e_w = w - w_WD_B;
    V3 feedback = Neg(kR) * e_R - kw * e_w;
    // PidController::ComputeInner: the attitude integral joins the feedback.
    if (p.law == LawKind::kPid) feedback = feedback - Ld3(&p.gain[18]) * Ld3(c.i_R);
    out.moment = InertiaTimes(p.inertia, p.full_nominal_inertia, feedback) +
                 Cross(w, InertiaTimes(p.inertia, p.full_nominal_inertia, w)) -
                 InertiaTimes(p.inertia, p.full_nominal_inertia, Cross(w, w_WD_B) - TMulV(R_e, dw_d));
    out.e_R = e_R;
  }
  return out;
}

// ApplyMotorLimits: per-motor clipping, mapped back when any motor clipped.
QUADSMC_PART void MotorLimits(const ChunkParams& p, V u[4], V* saturated) {
  const V l = Ld(p.arm_length_m), kq = Ld(p.yaw_moment_per_thrust_m);
  const V half = Sp(0.5);
  const V a = half * (u[0] + u[3] / kq);
  const V b = half * (u[0] - u[3] / kq);
  V T[4] = {half * (a - u[2] / l), half * (b + u[1] / l), half * (a + u[2] / l), half * (b - u[1] / l)};
  const V lo = Ld(p.thrust_min_N), hi = Ld(p.thrust_max_N);
  Mk sat = hn::Ne(hn::Zero(D()), hn::Zero(D()));  // all false
  for (V& Ti : T) {
    const V clipped = Clamp(Ti, lo, hi);
    sat = hn::Or(sat, hn::Ne(clipped, Ti));
    Ti = clipped;
  }
  sat = hn::And(sat, Flag(p.limits_enabled));
  const V u_sat[4] = {(T[0] + T[2]) + (T[1] + T[3]), (T[1] - T[3]) * l, (T[2] - T[0]) * l,
                      kq * (T[0] - T[1] + T[2] - T[3])};
  for (int j = 0; j < 4; ++j) u[j] = Sel(sat, u_sat[j], u[j]);
  *saturated = hn::IfThenElseZero(sat, Sp(1.0));
}

// R <- (3 R - R R^T R) / 2 on every lane's attitude rows.
QUADSMC_PART void Reorthonormalise(LaneState* x) {
  const M3 R = Ld9(&x->x[6]);
  M3 hR;
  for (int i = 0; i < 9; ++i) hR.m[i] = Sp(0.5) * R.m[i];
  M3 RRt;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      RRt.m[3 * i + j] = hR.m[3 * i] * R.m[3 * j] + hR.m[3 * i + 1] * R.m[3 * j + 1] + hR.m[3 * i + 2] * R.m[3 * j + 2];
    }
  }
  const M3 P = Mul(RRt, R);
  for (int i = 0; i < 9; ++i) St(Sp(1.5) * R.m[i] - P.m[i], &x->x[6 + i]);
}

// MetricsAccumulator::Add over lanes, operation for operation. Every lane is
// updated: a lane that stopped had its metrics finished when it stopped
// (MarkDiverged), so what it accumulates afterwards is never read. n (the
// sample count) is the same on every running lane: all start at step 0.
QUADSMC_PART void AddMetrics(double t, bool late, double n, double dt, const V3& e_p, const V3& e_R, const V u[4],
                             V saturated, V cos_tilt, MetricLanes* m) {
  const V vdt = Sp(dt);
  const V zero = hn::Zero(D()), one = Sp(1.0);
  const V inv_n = Sp(1.0 / n);
  const auto upd = [&](LaneArray* a, V v) { St(v, a); };
  const V settle = Ld(m->settle_band_m), within = Ld(m->within_band_m);
  const V ep[3] = {e_p.x, e_p.y, e_p.z};
  const V er[3] = {e_R.x, e_R.y, e_R.z};
  for (int i = 0; i < 3; ++i) {
    const V e = ep[i];
    if (n == 1.0) {
      upd(&m->p_min[i], e);
      upd(&m->p_max[i], e);
      upd(&m->r_first[i], er[i]);
    }
    const V a = hn::Abs(e);
    upd(&m->p_iae[i], Ld(m->p_iae[i]) + a * vdt);
    upd(&m->p_ise[i], Ld(m->p_ise[i]) + e * e * vdt);
    upd(&m->p_mae[i], MaxStd(Ld(m->p_mae[i]), a));
    const V mn = Ld(m->p_min[i]), mx = Ld(m->p_max[i]);
    upd(&m->p_min[i], Sel(hn::Lt(e, mn), e, mn));
    upd(&m->p_max[i], MaxStd(mx, e));
    if (late) upd(&m->p_sum_sq_late[i], Ld(m->p_sum_sq_late[i]) + e * e);
    upd(&m->p_last_violation_t[i], Sel(hn::Gt(a, settle), Sp(t), Ld(m->p_last_violation_t[i])));
    upd(&m->p_within[i], Sel(hn::Le(a, within), Ld(m->p_within[i]) + one, Ld(m->p_within[i])));
    // Overshoot: past the first zero crossing with respect to the first significant sign.
    V sign0 = Ld(m->p_sign0[i]);
    const Mk unset = hn::Eq(sign0, zero);
    sign0 = Sel(hn::And(unset, hn::Gt(a, Sp(1e-9))), Sel(hn::Gt(e, zero), one, hn::Neg(one)), sign0);
    upd(&m->p_sign0[i], sign0);
    const Mk has_sign = hn::Ne(sign0, zero);
    const V opposite = hn::Neg(sign0) * e;
    const Mk crossed = hn::Or(Flag(m->p_crossed[i]), hn::And(has_sign, hn::Gt(opposite, zero)));
    upd(&m->p_crossed[i], hn::IfThenElseZero(crossed, one));
    const V os = Ld(m->p_overshoot[i]);
    upd(&m->p_overshoot[i], Sel(hn::And(has_sign, crossed), MaxStd(os, opposite), os));
    // Welford.
    const V mean = Ld(m->p_mean[i]);
    const V delta = e - mean;
    const V mean_new = mean + delta * inv_n;
    upd(&m->p_mean[i], mean_new);
    upd(&m->p_m2[i], Ld(m->p_m2[i]) + delta * (e - mean_new));
    // Attitude error.
    const V r = er[i];
    const V ra = hn::Abs(r);
    upd(&m->r_iae[i], Ld(m->r_iae[i]) + ra * vdt);
    upd(&m->r_ise[i], Ld(m->r_ise[i]) + r * r * vdt);
    upd(&m->r_mae[i], MaxStd(Ld(m->r_mae[i]), ra));
    if (late) upd(&m->r_sum_sq_late[i], Ld(m->r_sum_sq_late[i]) + r * r);
  }
  if (late) upd(&m->eR_sq_late, Ld(m->eR_sq_late) + Dot(e_R, e_R));
  for (int j = 0; j < 4; ++j) {
    upd(&m->isci[j], Ld(m->isci[j]) + u[j] * u[j] * vdt);
    upd(&m->max_abs[j], MaxStd(Ld(m->max_abs[j]), hn::Abs(u[j])));
    if (n > 1.0) upd(&m->chattering[j], Ld(m->chattering[j]) + hn::Abs(u[j] - Ld(m->u_prev[j])));
    upd(&m->u_prev[j], u[j]);
  }
  upd(&m->n_saturated, Ld(m->n_saturated) + saturated);
  const V mc = Ld(m->min_cos_tilt);
  upd(&m->min_cos_tilt, Sel(hn::Lt(cos_tilt, mc), cos_tilt, mc));
  upd(&m->n, Sp(n));
  if (late) upd(&m->n_late, Ld(m->n_late) + one);
}

// ---------------------------------------------------------------------------
// Actuator dynamics (ActuatorModel, quadsmc/core/actuator_dynamics.h) over lanes:
// the computation delay, the ESC's clipping, the rotor-speed model and the motor
// lag by its exact zero-order-hold solution, in the scalar model's operations.

// The motor states of the lanes with actuator dynamics, at the start of the current period
// (thrust [N], or rotor speed [rad/s] on rotor-speed lanes), and the command they settle to.
struct MotorLanes {
  LaneArray state_start[4], target[4];
};

// MotorMixer::ToInputs.
HWY_INLINE void MixerToInputs(const ChunkParams& p, const V T[4], V u[4]) {
  const V l = Ld(p.arm_length_m), kq = Ld(p.yaw_moment_per_thrust_m);
  u[0] = (T[0] + T[2]) + (T[1] + T[3]);
  u[1] = (T[1] - T[3]) * l;
  u[2] = (T[2] - T[0]) * l;
  u[3] = kq * (T[0] - T[1] + T[2] - T[3]);
}

// The command of `delay_periods` periods before step k (the first command before there was one):
// a ring of delay_slots commands, read lane by lane at the lane's own age, then written with u_cmd.
HWY_INLINE void DelayedCommand(const ChunkParams& p, long k, LaneArray* ring, const V u_cmd[4], V due[4]) {
  const long slots = p.delay_slots;
  if (k == 0) {
    for (long s = 0; s < slots; ++s) {
      for (int j = 0; j < 4; ++j) St(u_cmd[j], &ring[4 * s + j]);
    }
  }
  LaneArray read[4];
  for (int j = 0; j < 4; ++j) St(u_cmd[j], &read[j]);
  for (std::size_t l = 0; l < p.lanes; ++l) {
    const long d = static_cast<long>(p.delay_periods.v[l]);
    if (d == 0) continue;
    const long s = ((k - d) % slots + slots) % slots;
    for (int j = 0; j < 4; ++j) read[j].v[l] = ring[4 * s + j].v[l];
  }
  for (int j = 0; j < 4; ++j) {
    due[j] = Ld(read[j]);
    St(u_cmd[j], &ring[4 * (k % slots) + j]);
  }
}

// Motor thrusts (or speeds) at s into the period: c + (x_k - c) exp(-s / tau) on lagged lanes
// (`decay` = exp(-s / tau) per lane), the target elsewhere; thrusts k_f w^2 on rotor-speed lanes.
HWY_INLINE void ThrustsAt(const ChunkParams& p, const MotorLanes& m, V decay, V T[4]) {
  const Mk lagged = Flag(p.lagged), rotor = Flag(p.rotor_speed);
  const V kf = Ld(p.thrust_coefficient);
  for (int i = 0; i < 4; ++i) {
    const V c = Ld(m.target[i]);
    const V x = Sel(lagged, c + (Ld(m.state_start[i]) - c) * decay, c);
    T[i] = Sel(rotor, kf * (x * x), x);
  }
}

// ActuatorModel::Step on the actuated lanes: takes this step's command u_cmd and leaves in u the
// inputs applied at the period's start, in `saturated` 1.0 where the ESC or the speed limit clipped
// (other lanes keep what u and `saturated` hold).
QUADSMC_PART void ActuatorStep(const ChunkParams& p, long k, LaneArray* ring, const V u_cmd[4], MotorLanes* m, V u[4],
                               V* saturated) {
  const Mk actuated = Flag(p.actuated);
  V due[4] = {u_cmd[0], u_cmd[1], u_cmd[2], u_cmd[3]};
  if (p.delay_slots > 0) DelayedCommand(p, k, ring, u_cmd, due);
  // ApplyMotorLimits: ToMotorThrusts, then the per-motor clip where limits are on.
  const V l = Ld(p.arm_length_m), kq = Ld(p.yaw_moment_per_thrust_m);
  const V half = Sp(0.5);
  const V a = half * (due[0] + due[3] / kq);
  const V b = half * (due[0] - due[3] / kq);
  V T[4] = {half * (a - due[2] / l), half * (b + due[1] / l), half * (a + due[2] / l), half * (b - due[1] / l)};
  const Mk limits = Flag(p.limits_enabled);
  const V lo = Ld(p.thrust_min_N), hi = Ld(p.thrust_max_N);
  Mk sat = hn::Ne(hn::Zero(D()), hn::Zero(D()));  // all false
  for (V& Ti : T) {
    const V clipped = Clamp(Ti, lo, hi);
    sat = hn::Or(sat, hn::And(limits, hn::Ne(clipped, Ti)));
    Ti = Sel(limits, clipped, Ti);
  }
  V u_sat[4];
  MixerToInputs(p, T, u_sat);
  V applied[4];
  for (int j = 0; j < 4; ++j) applied[j] = Sel(sat, u_sat[j], due[j]);
  // The target the motors settle to: the clipped thrust, or on rotor-speed lanes
  // w_c = min(sqrt(max(0, T) / k_f), w_max), where a clip at w_max also counts as saturated.
  V target[4] = {T[0], T[1], T[2], T[3]};
  if (p.any_rotor_speed) {
    const Mk rotor = Flag(p.rotor_speed);
    const V kf = Ld(p.thrust_coefficient), w_max = Ld(p.max_speed_radps);
    const V zero = hn::Zero(D());
    for (int i = 0; i < 4; ++i) {
      const V w_c = hn::Sqrt(Sel(hn::Lt(zero, T[i]), T[i], zero) / kf);
      const V w_clipped = Sel(hn::Lt(w_max, w_c), w_max, w_c);  // std::min(w_c, w_max)
      sat = hn::Or(sat, hn::And(rotor, hn::Ne(w_clipped, w_c)));
      target[i] = Sel(rotor, w_clipped, T[i]);
    }
  }
  // The lag's state at the end of the last period, by the exact solution over dt; the motors
  // start at the steady state of the first command.
  const Mk lagged = Flag(p.lagged);
  const V exp_dt = Ld(p.lag_exp_dt);
  for (int i = 0; i < 4; ++i) {
    const V c_prev = Ld(m->target[i]);
    const V carried = c_prev + (Ld(m->state_start[i]) - c_prev) * exp_dt;
    St(k > 0 ? Sel(lagged, carried, target[i]) : target[i], &m->state_start[i]);
    St(target[i], &m->target[i]);
  }
  // With a lag or the rotor-speed model the inputs come from the motor state at s = 0.
  if (p.any_lagged || p.any_rotor_speed) {
    V T0[4], u0[4];
    ThrustsAt(p, *m, Sp(1.0), T0);  // exp(-0 / tau) = 1
    MixerToInputs(p, T0, u0);
    const Mk from_motors = hn::Or(lagged, Flag(p.rotor_speed));
    for (int j = 0; j < 4; ++j) applied[j] = Sel(from_motors, u0[j], applied[j]);
  }
  for (int j = 0; j < 4; ++j) u[j] = Sel(actuated, applied[j], u[j]);
  *saturated = Sel(actuated, hn::IfThenElseZero(sat, Sp(1.0)), *saturated);
}

// The inputs of the lagged lanes at s into the period (ActuatorModel::InputsAt), into `in`.
QUADSMC_PART void LaggedInputs(const ChunkParams& p, const MotorLanes& m, double s, InputLanes* in) {
  LaneArray decay{};
  for (std::size_t l = 0; l < p.lanes; ++l) {
    decay.v[l] = p.lagged.v[l] != 0.0 ? std::exp(-s * p.lag_decay_per_s.v[l]) : 1.0;
  }
  V T[4], u[4];
  ThrustsAt(p, m, Ld(decay), T);
  MixerToInputs(p, T, u);
  const Mk lagged = Flag(p.lagged);
  St(Sel(lagged, u[0], Ld(in->thrust_N)), &in->thrust_N);
  for (int j = 0; j < 3; ++j) St(Sel(lagged, u[1 + j], Ld(in->moment_B_Nm[j])), &in->moment_B_Nm[j]);
}

// ---------------------------------------------------------------------------
// The run of one chunk, step by step (RunChunkImpl at the end).

// What a chunk's run changes from step to step.
struct ChunkRun {
  LaneState x;
  PlantLanes plant{};
  InputLanes input{};
  CascadeLanes cascade{};
  ReferenceLanes ref{};
  PhaseLanes phase;
  MotorLanes motors{};             ///< lanes with actuator dynamics
  LaneArray* delay_ring{nullptr};  ///< DelayRing of the context
  LaneArray active{};              ///< 1.0 on lanes still running
  double t_outer{0.0};
  bool first_outer{true};
};

// The run at t = 0: the start state, the vehicle before any step, every lane active.
HWY_INLINE void StartRun(const ChunkParams& p, ChunkContext* ctx, ChunkRun* run) {
  for (int i = 0; i < 18; ++i) run->x.x[i] = p.x0[i];
  InitPhase(p, &run->phase);
  for (std::size_t l = 0; l < kMaxLanes; ++l) run->active.v[l] = l < p.lanes ? 1.0 : 0.0;
  ApplyModelSteps(ctx, -1.0, &run->plant);  // the vehicle at t = 0, before any step
  run->delay_ring = DelayRing(ctx);
}

HWY_INLINE bool AnyActive(const ChunkRun& run) { return !hn::AllFalse(D(), Flag(run.active)); }

// Stops the running lanes whose state is not finite, before anything of step t is recorded.
HWY_INLINE void StopNonFiniteLanes(const ChunkParams& p, ChunkContext* ctx, double t, const MetricLanes& met,
                                   ChunkRun* run) {
  V sum = hn::Zero(D());
#pragma GCC unroll 18
  for (int i = 0; i < 18; ++i) sum = sum + Ld(run->x.x[i]);
  const Mk bad = hn::And(hn::Not(hn::IsFinite(sum)), Flag(run->active));
  if (hn::AllFalse(D(), bad)) return;
  LaneArray b{};
  St(hn::IfThenElseZero(bad, Sp(1.0)), &b);
  for (std::size_t l = 0; l < p.lanes; ++l) {
    if (b.v[l] != 0.0) {
      MarkDiverged(ctx, l, t, "non-finite state", run->x.x, met);
      run->active.v[l] = 0.0;
    }
  }
}

// The reference of the step j = k mod outer_every into its outer period (the analytic lanes over
// lanes, the others lane by lane) and, at outer
// steps, the position loop.
HWY_INLINE void ReferenceAndOuterStep(const ChunkParams& p, ChunkContext* ctx, int j, double t, ChunkRun* run) {
  const bool outer = j == 0;
  AnalyticReferences(p, t, outer, j, &run->phase, &run->ref);
  if (p.any_scalar_reference || (outer && (run->first_outer || p.any_feedforward_rates))) {
    EvaluateReferences(ctx, t, outer, run->first_outer, run->active, &run->ref);
  }
  if (!outer) return;
  OuterStep(p, run->ref, run->x, run->first_outer, &run->cascade);
  run->t_outer = t;
  run->first_outer = false;
}

// The inputs u = (thrust, moment) applied from step k, after the motor limits or, on lanes with
// actuator dynamics, after the delay, the ESC and the motors; sets the plant's held input.
HWY_INLINE void CommandInputs(const ChunkParams& p, const InnerOut& inner, bool any_limits, long k, ChunkRun* run,
                              V u[4], V* saturated) {
  const M3 R = Ld9(&run->x.x[6]);
  const V3 F = Ld3(run->cascade.force_W_N);
  const V u_cmd[4] = {F.x * R.m[2] + F.y * R.m[5] + F.z * R.m[8], inner.moment.x, inner.moment.y, inner.moment.z};
  for (int j = 0; j < 4; ++j) u[j] = u_cmd[j];
  *saturated = hn::Zero(D());
  if (any_limits) MotorLimits(p, u, saturated);  // without limits it would select u and 0 on every lane
  if (p.any_actuated) ActuatorStep(p, k, run->delay_ring, u_cmd, &run->motors, u, saturated);
  St(u[0], &run->input.thrust_N);
  for (int j = 0; j < 3; ++j) St(u[1 + j], &run->input.moment_B_Nm[j]);
}

// Position error of step t (zero on attitude-only lanes).
HWY_INLINE V3 PositionError(const ChunkParams& p, const ChunkRun& run) {
  const V zero = hn::Zero(D());
  const V3 zero3{zero, zero, zero};
  return Sel3(Flag(p.attitude_only), zero3, Ld3(run.ref.p) - Ld3(&run.x.x[0]));
}

// Stops the running lanes past a divergence limit, checked in the scalar loop's order (the first
// one that trips is the reason).
// Returns true when some lane stopped.
HWY_INLINE bool StopLanesPastLimits(const ChunkParams& p, ChunkContext* ctx, double t, const V3& e_p, V cos_tilt,
                                    const MetricLanes& met, ChunkRun* run) {
  const Mk positional = hn::Not(Flag(p.attitude_only));
  const Mk tilt = hn::And(positional, hn::Lt(cos_tilt, Ld(p.cos_max_tilt)));
  const Mk pos_err = hn::And(positional, hn::Gt(hn::Sqrt(Dot(e_p, e_p)), Ld(p.max_position_error_m)));
  const V3 w = Ld3(&run->x.x[15]);
  const Mk rate = hn::Gt(hn::Sqrt(Dot(w, w)), Ld(p.max_angular_rate_radps));
  const Mk any = hn::And(hn::Or(hn::Or(tilt, pos_err), rate), Flag(run->active));
  if (hn::AllFalse(D(), any)) return false;
  const V one = Sp(1.0);
  LaneArray ta{}, pa{}, ra{};
  St(hn::IfThenElseZero(tilt, one), &ta);
  St(hn::IfThenElseZero(pos_err, one), &pa);
  St(hn::IfThenElseZero(rate, one), &ra);
  for (std::size_t l = 0; l < p.lanes; ++l) {
    if (run->active.v[l] == 0.0) continue;
    const char* why = ta.v[l] != 0.0   ? "tilt past the limit"
                      : pa.v[l] != 0.0 ? "position error past the limit"
                      : ra.v[l] != 0.0 ? "angular rate past the limit"
                                       : nullptr;
    if (why != nullptr) {
      MarkDiverged(ctx, l, t, why, run->x.x, met);
      run->active.v[l] = 0.0;
    }
  }
  return true;
}

// A stopped lane rests at the origin with zero input: its numbers are no longer read, and this
// keeps them finite (no NaN or overflow work).
HWY_INLINE void RestStoppedLanes(const ChunkParams& p, ChunkRun* run) {
  const Mk stopped = hn::Not(Flag(run->active));
  if (hn::AllFalse(D(), stopped)) return;
  const V zero = hn::Zero(D());
  for (int i = 0; i < 18; ++i) {
    const double rest = (i == 6 || i == 10 || i == 14) ? 1.0 : 0.0;
    St(Sel(stopped, Sp(rest), Ld(run->x.x[i])), &run->x.x[i]);
  }
  St(Sel(stopped, zero, Ld(run->input.thrust_N)), &run->input.thrust_N);
  for (int j = 0; j < 3; ++j) St(Sel(stopped, zero, Ld(run->input.moment_B_Nm[j])), &run->input.moment_B_Nm[j]);
  if (!p.any_lagged) return;
  // Lagged lanes read their inputs from the motor state inside the step: at rest it gives zero.
  for (int i = 0; i < 4; ++i) {
    St(Sel(stopped, zero, Ld(run->motors.state_start[i])), &run->motors.state_start[i]);
    St(Sel(stopped, zero, Ld(run->motors.target[i])), &run->motors.target[i]);
  }
}

using LaneRk4 = boost::numeric::odeint::runge_kutta4<LaneState, double, LaneState, double, LaneAlgebra, LaneOperations>;

// The plant over one control period from t: `substeps` RK4 steps under the held input (on lagged
// lanes, the motors' inputs at each stage time), then the attitude's polar step at the end of each
// outer period.
HWY_INLINE void AdvancePlant(const ChunkParams& p, ChunkContext* ctx, long k, double t, LaneRk4* rk4, ChunkRun* run) {
  const auto system = [&](const LaneState& xs, LaneState& dxdt, double ts) {
    if (p.any_external) EvaluateExternal(ctx, ts, run->input.force_W_N, run->input.torque_B_Nm);
    PlantRhs(run->plant, run->input, xs, dxdt);
  };
  const auto lagged_system = [&](const LaneState& xs, LaneState& dxdt, double ts) {
    LaggedInputs(p, run->motors, ts - t, &run->input);
    system(xs, dxdt, ts);
  };
  const double h = p.dt_s / p.substeps;
  if (p.any_lagged) {
    for (int j = 0; j < p.substeps; ++j) rk4->do_step(lagged_system, run->x, t + j * h, h);
  } else {
    for (int j = 0; j < p.substeps; ++j) rk4->do_step(system, run->x, t + j * h, h);
  }
  if ((k + 1) % p.outer_every == 0) Reorthonormalise(&run->x);
}

void RunChunkImpl(const ChunkParams& p, ChunkContext* ctx, MetricLanes* metrics) {
  static_assert(HWY_MAX_BYTES / sizeof(double) <= kMaxLanes, "LaneArray too narrow for this target");
  if (hn::Lanes(D()) != p.lanes) return;  // the caller sized the chunk for another target: nothing to run
  ChunkRun run;
  StartRun(p, ctx, &run);
  MetricLanes& met = *metrics;
  LaneRk4 rk4;
  const bool any_limits = !hn::AllFalse(D(), Flag(p.limits_enabled));
  for (long k = 0; k < p.n_steps; ++k) {
    const double t = static_cast<double>(k) * p.dt_s;
    if (p.any_model_steps) ApplyModelSteps(ctx, t, &run.plant);
    StopNonFiniteLanes(p, ctx, t, met, &run);
    if (!AnyActive(run)) break;
    ReferenceAndOuterStep(p, ctx, static_cast<int>(k % p.outer_every), t, &run);
    const InnerOut inner = InnerStep(p, run.cascade, run.x, t - run.t_outer);
    V u[4], saturated;
    CommandInputs(p, inner, any_limits, k, &run, u, &saturated);
    const V3 e_p = PositionError(p, run);
    const V cos_tilt = Ld(run.x.x[14]);  // e3 . R_WB e3
    const bool late = t >= p.late_start_s - 1e-12;
    AddMetrics(t, late, static_cast<double>(k + 1), p.dt_s, e_p, inner.e_R, u, saturated, cos_tilt, &met);
    if (StopLanesPastLimits(p, ctx, t, e_p, cos_tilt, met, &run) && !AnyActive(run)) break;
    RestStoppedLanes(p, &run);
    AdvancePlant(p, ctx, k, t, &rk4, &run);
  }
  Finish(ctx, run.x.x, run.active, met);
}

std::size_t LaneWidthImpl() { return hn::Lanes(D()); }

}  // namespace HWY_NAMESPACE
}  // namespace quadsmc::batch_detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace quadsmc::batch_detail {

HWY_EXPORT(RunChunkImpl);
HWY_EXPORT(LaneWidthImpl);

void RunChunk(const ChunkParams& params, ChunkContext* ctx, MetricLanes* metrics) {
  HWY_DYNAMIC_DISPATCH(RunChunkImpl)(params, ctx, metrics);
}

std::size_t DispatchedLaneWidth() { return HWY_DYNAMIC_DISPATCH(LaneWidthImpl)(); }

const char* DispatchedTargetName() {
#if defined(QUADSMC_BATCH_STATIC)
  return hwy::TargetName(HWY_STATIC_TARGET);
#else
  // The dispatched target is the best one both compiled and supported.
  const int64_t targets = hwy::SupportedTargets() & HWY_TARGETS;
  return hwy::TargetName(targets & -targets);
#endif
}

}  // namespace quadsmc::batch_detail
#endif  // HWY_ONCE
