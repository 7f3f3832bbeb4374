#include "bench/minimal_baseline.h"

namespace quadsmc::bench {
namespace {

constexpr double kMass = 2.0, kGravity = 9.81, kDt = 0.001;

// x: p (3), v (3), R row-major (9), w (3); u: thrust, moment (3); unit inertia.
void Derivative(const double* x, const double* u, double* dx) {
  const double* R = x + 6;
  const double* w = x + 15;
  for (int i = 0; i < 3; ++i) {
    dx[i] = x[3 + i];
    dx[3 + i] = u[0] * R[3 * i + 2] / kMass - (i == 2 ? kGravity : 0.0);
  }
  for (int r = 0; r < 3; ++r) {
    const double r0 = R[3 * r], r1 = R[3 * r + 1], r2 = R[3 * r + 2];
    dx[6 + 3 * r] = r1 * w[2] - r2 * w[1];
    dx[7 + 3 * r] = r2 * w[0] - r0 * w[2];
    dx[8 + 3 * r] = r0 * w[1] - r1 * w[0];
  }
  dx[15] = u[1];  // w x J w = 0 for J = I
  dx[16] = u[2];
  dx[17] = u[3];
}

void Control(double t, const double* x, double* u) {
  const double p_d[3] = {std::cos(t), std::sin(t), 1.0 + 0.2 * t};
  const double v_d[3] = {-std::sin(t), std::cos(t), 0.2};
  const double a_d[3] = {-std::cos(t), -std::sin(t), 0.0};
  double A[3];
  for (int i = 0; i < 3; ++i) A[i] = -18.0 * (x[i] - p_d[i]) - 10.0 * (x[3 + i] - v_d[i]) + a_d[i];
  A[2] += kGravity;
  const double n = std::sqrt(A[0] * A[0] + A[1] * A[1] + A[2] * A[2]);
  const double z[3] = {A[0] / n, A[1] / n, A[2] / n};
  // y = z x e1 normalised, x = y x z (heading along world x).
  double y[3] = {0.0, z[2], -z[1]};
  const double ny = std::sqrt(y[1] * y[1] + y[2] * y[2]);
  for (double& c : y) c /= ny;
  const double xd[3] = {y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0]};
  const double Rd[9] = {xd[0], y[0], z[0], xd[1], y[1], z[1], xd[2], y[2], z[2]};
  const double* R = x + 6;
  double Re[9];  // Rd^T R
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) Re[3 * i + j] = Rd[i] * R[j] + Rd[3 + i] * R[3 + j] + Rd[6 + i] * R[6 + j];
  }
  const double e_R[3] = {0.5 * (Re[7] - Re[5]), 0.5 * (Re[2] - Re[6]), 0.5 * (Re[3] - Re[1])};
  u[0] = kMass * (A[0] * R[2] + A[1] * R[5] + A[2] * R[8]);
  for (int i = 0; i < 3; ++i) u[1 + i] = -50.0 * e_R[i] - 15.0 * x[15 + i];
}

}  // namespace

double MinimalLeePdHelix(double duration_s) {
  double x[18] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  double u[4];
  double k1[18], k2[18], k3[18], k4[18], tmp[18];
  const long n = std::lround(duration_s / kDt);
  for (long k = 0; k < n; ++k) {
    Control(static_cast<double>(k) * kDt, x, u);
    Derivative(x, u, k1);
    for (int i = 0; i < 18; ++i) tmp[i] = x[i] + 0.5 * kDt * k1[i];
    Derivative(tmp, u, k2);
    for (int i = 0; i < 18; ++i) tmp[i] = x[i] + 0.5 * kDt * k2[i];
    Derivative(tmp, u, k3);
    for (int i = 0; i < 18; ++i) tmp[i] = x[i] + kDt * k3[i];
    Derivative(tmp, u, k4);
    for (int i = 0; i < 18; ++i) x[i] += kDt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  return x[0];
}

}  // namespace quadsmc::bench
