#include "quadsmc/core/trajectory.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadsmc {
namespace {

// Index i of the segment [t[i], t[i+1]) holding t, clamped to the valid range.
std::size_t SegmentIndex(const std::vector<double>& t, double time) {
  if (time <= t.front()) return 0;
  const auto it = std::upper_bound(t.begin(), t.end(), time);
  const std::size_t i = static_cast<std::size_t>(it - t.begin());
  return std::min(i - 1, t.size() - 2);
}

// Rest-to-rest blend b(tau), tau in [0, 1], with derivatives d^k b / d tau^k, k = 0..4.
void Blend(double tau, bool septic, double b[5]) {
  const double t = std::clamp(tau, 0.0, 1.0);
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t, t6 = t5 * t, t7 = t6 * t;
  if (!septic) {
    // Minimum jerk: b = 10 t^3 - 15 t^4 + 6 t^5.
    b[0] = 10 * t3 - 15 * t4 + 6 * t5;
    b[1] = 30 * t2 - 60 * t3 + 30 * t4;
    b[2] = 60 * t - 180 * t2 + 120 * t3;
    b[3] = 60 - 360 * t + 360 * t2;
    b[4] = -360 + 720 * t;
  } else {
    // Minimum snap: b = 35 t^4 - 84 t^5 + 70 t^6 - 20 t^7.
    b[0] = 35 * t4 - 84 * t5 + 70 * t6 - 20 * t7;
    b[1] = 140 * t3 - 420 * t4 + 420 * t5 - 140 * t6;
    b[2] = 420 * t2 - 1680 * t3 + 2100 * t4 - 840 * t5;
    b[3] = 840 * t - 5040 * t2 + 8400 * t3 - 4200 * t4;
    b[4] = 840 - 10080 * t + 25200 * t2 - 16800 * t3;
  }
  if (tau <= 0.0 || tau >= 1.0) {
    for (int k = 1; k < 5; ++k) b[k] = 0.0;
  }
}

struct Evaluator {
  double t;

  FlatReference operator()(const HelixTrajectory& h) const {
    FlatReference r;
    const double w = h.omega_radps, c = std::cos(w * t), s = std::sin(w * t), R = h.radius_m;
    r.p_WD = Vec3d(R * c, R * s, h.z0_m + h.climb_mps * t);
    r.v_WD_W = Vec3d(-R * w * s, R * w * c, h.climb_mps);
    r.a_WD_W = Vec3d(-R * w * w * c, -R * w * w * s, 0.0);
    r.j_WD_W = Vec3d(R * w * w * w * s, -R * w * w * w * c, 0.0);
    r.s_WD_W = Vec3d(R * w * w * w * w * c, R * w * w * w * w * s, 0.0);
    r.yaw_rad = h.yaw_rate_radps * t;
    r.yaw_rate_radps = h.yaw_rate_radps;
    return r;
  }

  FlatReference operator()(const VerticalCircleTrajectory& v) const {
    FlatReference r;
    const Vec3d u(std::cos(v.plane_azimuth_rad), std::sin(v.plane_azimuth_rad), 0.0);
    const Vec3d e3 = Vec3d::UnitZ();
    const double w = v.omega_radps, c = std::cos(w * t), s = std::sin(w * t), R = v.radius_m;
    r.p_WD = v.center_W + R * (c * u + s * e3);
    r.v_WD_W = R * w * (-s * u + c * e3);
    r.a_WD_W = -R * w * w * (c * u + s * e3);
    r.j_WD_W = R * w * w * w * (s * u - c * e3);
    r.s_WD_W = R * w * w * w * w * (c * u + s * e3);
    r.yaw_rad = v.yaw_rad;
    return r;
  }

  FlatReference operator()(const PolylineTrajectory& p) const {
    FlatReference r;
    r.yaw_rad = p.yaw_rate_radps * t;
    r.yaw_rate_radps = p.yaw_rate_radps;
    if (t >= p.t_s.back()) {
      r.p_WD = p.corners_W.back();
      return r;
    }
    const std::size_t i = SegmentIndex(p.t_s, t);
    const double dt = p.t_s[i + 1] - p.t_s[i];
    const double tau = std::max(0.0, t - p.t_s[i]) / dt;
    r.v_WD_W = (p.corners_W[i + 1] - p.corners_W[i]) / dt;
    r.p_WD = p.corners_W[i] + tau * (p.corners_W[i + 1] - p.corners_W[i]);
    return r;
  }

  FlatReference operator()(const HoverStepTrajectory& h) const {
    FlatReference r;
    const bool after = t >= h.t_step_s;
    r.p_WD = after ? h.p1_W : h.p0_W;
    r.yaw_rad = after ? h.yaw1_rad : h.yaw0_rad;
    return r;
  }

  FlatReference operator()(const WaypointTrajectory& w) const {
    FlatReference r;
    const std::size_t i = SegmentIndex(w.t_s, t);
    const double T = w.t_s[i + 1] - w.t_s[i];
    double b[5];
    Blend((t - w.t_s[i]) / T, w.minimum_snap, b);
    const Vec3d dp = w.p_WD[i + 1] - w.p_WD[i];
    const double dyaw = w.yaw_rad[i + 1] - w.yaw_rad[i];
    r.p_WD = w.p_WD[i] + b[0] * dp;
    r.v_WD_W = b[1] / T * dp;
    r.a_WD_W = b[2] / (T * T) * dp;
    r.j_WD_W = b[3] / (T * T * T) * dp;
    r.s_WD_W = b[4] / (T * T * T * T) * dp;
    r.yaw_rad = w.yaw_rad[i] + b[0] * dyaw;
    r.yaw_rate_radps = b[1] / T * dyaw;
    r.yaw_acc_radps2 = b[2] / (T * T) * dyaw;
    return r;
  }

  FlatReference operator()(const SampledTrajectory& s) const { return s.Evaluate(t); }

  FlatReference operator()(const AttitudeOnlyTrajectory&) const { return FlatReference{}; }
};

}  // namespace

SampledTrajectory::SampledTrajectory(std::vector<double> t_s, const std::vector<Vec3d>& p_WD,
                                     const std::vector<double>& yaw_rad)
    : t_(std::move(t_s)) {
  if (t_.size() < 2 || p_WD.size() != t_.size() || yaw_rad.size() != t_.size()) {
    throw std::invalid_argument("sampled trajectory needs >= 2 rows of equal length");
  }
  for (std::size_t i = 1; i < t_.size(); ++i) {
    if (!(t_[i] > t_[i - 1])) throw std::invalid_argument("sampled trajectory times must increase strictly");
  }
  std::vector<double> col(t_.size());
  for (int k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < t_.size(); ++i) col[i] = p_WD[i][k];
    (k == 0 ? x_ : k == 1 ? y_ : z_) = Fit(t_, col);
  }
  yaw_ = Fit(t_, yaw_rad);
}

SampledTrajectory::Spline SampledTrajectory::Fit(const std::vector<double>& t, const std::vector<double>& y) {
  // Natural cubic spline: m_0 = m_{n-1} = 0 and, inside,
  // h_{i-1} m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_i m_{i+1} = 6 (d_i - d_{i-1}),
  // d_i = (y_{i+1} - y_i) / h_i. Solved with the Thomas algorithm.
  const std::size_t n = t.size();
  Spline s{y, std::vector<double>(n, 0.0)};
  if (n < 3) return s;
  std::vector<double> c(n, 0.0), d(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
    const double rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
    const double diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
    c[i] = h1 / diag;
    d[i] = (rhs - h0 * d[i - 1]) / diag;
  }
  for (std::size_t i = n - 2; i >= 1; --i) {
    s.m[i] = d[i] - c[i] * s.m[i + 1];
  }
  return s;
}

void SampledTrajectory::EvalSpline(const Spline& s, double t, double out[4]) const {
  if (t <= t_.front() || t >= t_.back()) {
    // Hold the end value outside the samples.
    out[0] = t <= t_.front() ? s.y.front() : s.y.back();
    out[1] = out[2] = out[3] = 0.0;
    return;
  }
  const std::size_t i = SegmentIndex(t_, t);
  const double h = t_[i + 1] - t_[i];
  const double a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
  const double m0 = s.m[i], m1 = s.m[i + 1];
  out[0] = a * s.y[i] + b * s.y[i + 1] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
  out[1] = (s.y[i + 1] - s.y[i]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0 + (3.0 * b * b - 1.0) / 6.0 * h * m1;
  out[2] = a * m0 + b * m1;
  out[3] = (m1 - m0) / h;
}

FlatReference SampledTrajectory::Evaluate(double t) const {
  FlatReference r;
  double o[4];
  const Spline* axes[3] = {&x_, &y_, &z_};
  for (int k = 0; k < 3; ++k) {
    EvalSpline(*axes[k], t, o);
    r.p_WD[k] = o[0];
    r.v_WD_W[k] = o[1];
    r.a_WD_W[k] = o[2];
    r.j_WD_W[k] = o[3];
  }
  EvalSpline(yaw_, t, o);
  r.yaw_rad = o[0];
  r.yaw_rate_radps = o[1];
  r.yaw_acc_radps2 = o[2];
  return r;
}

FlatReference Trajectory::Evaluate(double t) const { return std::visit(Evaluator{t}, impl_); }

Vec3d Trajectory::EvaluatePosition(double t) const {
  // Closed forms for the periodic references (one sincos instead of the full
  // derivative chain); everything else is cheap enough through Evaluate.
  if (const auto* h = std::get_if<HelixTrajectory>(&impl_)) {
    return Vec3d(h->radius_m * std::cos(h->omega_radps * t), h->radius_m * std::sin(h->omega_radps * t),
                 h->z0_m + h->climb_mps * t);
  }
  if (const auto* c = std::get_if<VerticalCircleTrajectory>(&impl_)) {
    const Vec3d u(std::cos(c->plane_azimuth_rad), std::sin(c->plane_azimuth_rad), 0.0);
    return c->center_W + c->radius_m * (std::cos(c->omega_radps * t) * u + std::sin(c->omega_radps * t) * Vec3d::UnitZ());
  }
  return Evaluate(t).p_WD;
}

InnerRatePositions::InnerRatePositions(const Trajectory& trajectory, double dt_s, int steps_per_outer)
    : trajectory_(trajectory), dt_s_(dt_s), steps_per_outer_(std::max(1, steps_per_outer)) {
  if (const auto* h = std::get_if<HelixTrajectory>(&trajectory.impl())) {
    omega_radps_ = h->omega_radps;
    periodic_ = true;
  } else if (const auto* c = std::get_if<VerticalCircleTrajectory>(&trajectory.impl())) {
    omega_radps_ = c->omega_radps;
    periodic_ = true;
  }
  if (!periodic_) return;
  for (long j = 0; j < steps_per_outer_; ++j) {
    const double angle = omega_radps_ * (static_cast<double>(j) * dt_s_);
    cos_j_.push_back(std::cos(angle));
    sin_j_.push_back(std::sin(angle));
  }
}

Vec3d InnerRatePositions::At(long k) {
  const double t = static_cast<double>(k) * dt_s_;
  if (!periodic_ || k < 0) return trajectory_.EvaluatePosition(t);
  const long k0 = k - k % steps_per_outer_;
  if (k0 != k0_) {
    const double angle0 = omega_radps_ * (static_cast<double>(k0) * dt_s_);
    cos0_ = std::cos(angle0);
    sin0_ = std::sin(angle0);
    k0_ = k0;
  }
  const auto j = static_cast<std::size_t>(k - k0);
  // cos(a + b) = cos a cos b - sin a sin b, sin(a + b) = sin a cos b + cos a sin b.
  const double c = cos0_ * cos_j_[j] - sin0_ * sin_j_[j];
  const double s = sin0_ * cos_j_[j] + cos0_ * sin_j_[j];
  if (const auto* h = std::get_if<HelixTrajectory>(&trajectory_.impl())) {
    return Vec3d(h->radius_m * c, h->radius_m * s, h->z0_m + h->climb_mps * t);
  }
  const auto& vc = std::get<VerticalCircleTrajectory>(trajectory_.impl());
  const Vec3d u(std::cos(vc.plane_azimuth_rad), std::sin(vc.plane_azimuth_rad), 0.0);
  return vc.center_W + vc.radius_m * (c * u + s * Vec3d::UnitZ());
}

AttitudeReference Trajectory::EvaluateAttitude(double t) const {
  AttitudeReference a;
  const auto* att = std::get_if<AttitudeOnlyTrajectory>(&impl_);
  if (att == nullptr) return a;
  const double c = std::cos(M_PI * t), s = std::sin(M_PI * t);
  // eq. (35) with entry (3,2) = +1 as printed (det -1), or -1 (proper, docs/errata.md E3).
  a.R_WD << c, 0.0, -s, s, 0.0, c, 0.0, att->printed_improper ? 1.0 : -1.0, 0.0;
  // R_WD = Rz(pi t) Rx(-pi/2): body rate R_WD^T dR_WD = pi hat(Rx(pi/2) e3) = hat((0, -pi, 0)).
  a.w_WD_D = Vec3d(0.0, -M_PI, 0.0);
  return a;
}

Trajectory PaperHelix() { return Trajectory(HelixTrajectory{}, "helix"); }

Trajectory PaperVerticalCircle() { return Trajectory(VerticalCircleTrajectory{}, "circle"); }

Trajectory PaperRectangle() {
  PolylineTrajectory p;
  p.t_s = {0.0, 4.0, 8.0, 12.0, 16.0, 20.0};
  p.corners_W = {Vec3d(0, 0, 0), Vec3d(0, 0, 2), Vec3d(0, 2, 2), Vec3d(2, 2, 2), Vec3d(2, 0, 2), Vec3d(0, 0, 2)};
  p.yaw_rate_radps = M_PI;
  return Trajectory(p, "rectangle");
}

Trajectory PaperAttitudeReference(bool printed_improper) {
  return Trajectory(AttitudeOnlyTrajectory{printed_improper}, printed_improper ? "attitude_printed" : "attitude");
}

}  // namespace quadsmc
