#include "quadsmc/core/desired_attitude.h"

#include <array>
#include <cmath>

namespace quadsmc {
namespace {

// Second-order truncated Taylor number: value, first and second time derivative.
// Arithmetic follows the product and chain rules up to second order.
struct Taylor2 {
  double v{0}, d{0}, dd{0};
};
Taylor2 operator+(Taylor2 a, Taylor2 b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
Taylor2 operator-(Taylor2 a, Taylor2 b) { return {a.v - b.v, a.d - b.d, a.dd - b.dd}; }
Taylor2 operator*(Taylor2 a, Taylor2 b) { return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd}; }
Taylor2 Inverse(Taylor2 a) {
  // f = 1/x: f' = -x'/x^2, f'' = 2 x'^2 / x^3 - x'' / x^2.
  const double i = 1.0 / a.v;
  return {i, -a.d * i * i, 2.0 * a.d * a.d * i * i * i - a.dd * i * i};
}
Taylor2 Sqrt(Taylor2 a) {
  // f = sqrt(x): f' = x' / (2 f), f'' = x'' / (2 f) - x'^2 / (4 f^3).
  const double f = std::sqrt(a.v);
  return {f, a.d / (2 * f), a.dd / (2 * f) - a.d * a.d / (4 * f * f * f)};
}
Taylor2 Cos(Taylor2 a) { return {std::cos(a.v), -std::sin(a.v) * a.d, -std::cos(a.v) * a.d * a.d - std::sin(a.v) * a.dd}; }
Taylor2 Sin(Taylor2 a) { return {std::sin(a.v), std::cos(a.v) * a.d, -std::sin(a.v) * a.d * a.d + std::cos(a.v) * a.dd}; }

using TVec = std::array<Taylor2, 3>;
TVec Cross(const TVec& a, const TVec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
TVec Normalized(const TVec& a) {
  const Taylor2 inv = Inverse(Sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]));
  return {a[0] * inv, a[1] * inv, a[2] * inv};
}
double NormV(const TVec& a) { return std::sqrt(a[0].v * a[0].v + a[1].v * a[1].v + a[2].v * a[2].v); }

// The construction of DesiredRotation on Taylor numbers; columns x, y, z.
std::array<TVec, 3> DesiredRotationT(const TVec& A, Taylor2 yaw) {
  const TVec z = Normalized(A);
  const TVec xf = {Cos(yaw), Sin(yaw), Taylor2{}};
  TVec y_raw = Cross(z, xf);
  TVec y;
  TVec x;
  if (NormV(y_raw) > 1e-6) {
    y = Normalized(y_raw);
    x = Cross(y, z);
  } else {
    const Taylor2 minus_one{-1.0, 0.0, 0.0};
    const TVec yf = {minus_one * Sin(yaw), Cos(yaw), Taylor2{}};
    x = Normalized(Cross(yf, z));
    y = Cross(z, x);
  }
  return {x, y, z};
}

}  // namespace

Mat3d DesiredRotation(const Vec3d& thrust_vector_W, double yaw_rad, const Vec3d& fallback_z_W) {
  const double n = thrust_vector_W.norm();
  const Vec3d z = n > 1e-9 ? Vec3d(thrust_vector_W / n) : fallback_z_W.normalized();
  const Vec3d xf(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Vec3d y_raw = z.cross(xf);
  Mat3d R;
  const double ny = y_raw.norm();
  if (ny > 1e-6) {
    const Vec3d y = y_raw / ny;
    R.col(0) = y.cross(z);
    R.col(1) = y;
  } else {
    const Vec3d yf(-std::sin(yaw_rad), std::cos(yaw_rad), 0.0);
    const Vec3d x = yf.cross(z).normalized();
    R.col(0) = x;
    R.col(1) = z.cross(x);
  }
  R.col(2) = z;
  return R;
}

Mat3d DesiredRotationAsPrinted(const Vec3d& thrust_vector_W, double yaw_rad) {
  const Vec3d z = thrust_vector_W.normalized();
  const Vec3d xf(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Vec3d b = xf.cross(z).normalized();
  Mat3d R;
  R.col(0) = b.cross(z);
  R.col(1) = b;
  R.col(2) = z;
  return R;
}

AttitudeReference FeedforwardAttitude(const FlatReference& ref, double gravity_mps2, const Vec3d& drag_per_mass_1ps) {
  TVec A;
  for (int i = 0; i < 3; ++i) {
    const double k = drag_per_mass_1ps[i];
    A[i] = {ref.a_W[i] + k * ref.v_W[i] + (i == 2 ? gravity_mps2 : 0.0), ref.j_W[i] + k * ref.a_W[i],
            ref.s_W[i] + k * ref.j_W[i]};
  }
  AttitudeReference out;
  if (NormV(A) < 1e-9) {
    // Free fall commanded: no thrust direction, so no defined attitude rates.
    out.R_WD = DesiredRotation(Vec3d::UnitZ(), ref.yaw, Vec3d::UnitZ());
    return out;
  }
  const auto cols = DesiredRotationT(A, Taylor2{ref.yaw, ref.yaw_rate, ref.yaw_acc});
  Mat3d R, dR, ddR;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      R(r, c) = cols[c][r].v;
      dR(r, c) = cols[c][r].d;
      ddR(r, c) = cols[c][r].dd;
    }
  }
  out.R_WD = R;
  // hat(w) = R^T dR; d/dt hat(w) = R^T ddR + dR^T dR, whose second term is
  // symmetric (-hat(w)^2), so dw is the vee of the skew part of R^T ddR.
  out.w_WD_D = Vee(Mat3d(R.transpose() * dR));
  const Mat3d RtddR = R.transpose() * ddR;
  out.dw_WD_D = 0.5 * VeeOfAntisymmetrised(RtddR);
  return out;
}

RateDifferentiator::RateDifferentiator(double period_s, double time_constant_s)
    : period_s_(period_s), alpha_(period_s / (time_constant_s + period_s)) {}

void RateDifferentiator::Initialize(const AttitudeReference& ref, RateDifferentiatorState* state) const {
  state->R_prev = ref.R_WD;
  state->w_D = ref.w_WD_D;
  state->dw_D = ref.dw_WD_D;
  state->initialized = true;
  state->hold_next = true;
}

AttitudeReference RateDifferentiator::Update(const Mat3d& R_WD, RateDifferentiatorState* state) const {
  if (!state->initialized) {
    Initialize(AttitudeReference{R_WD, Vec3d::Zero(), Vec3d::Zero()}, state);
    state->hold_next = false;
  } else if (state->hold_next) {
    state->hold_next = false;
    state->R_prev = R_WD;
  } else {
    const Vec3d w_raw = LogSO3(state->R_prev.transpose() * R_WD) / period_s_;
    const Vec3d w_prev = state->w_D;
    state->w_D += alpha_ * (w_raw - state->w_D);
    state->dw_D += alpha_ * ((state->w_D - w_prev) / period_s_ - state->dw_D);
    state->R_prev = R_WD;
  }
  return AttitudeReference{R_WD, state->w_D, state->dw_D};
}

}  // namespace quadsmc
