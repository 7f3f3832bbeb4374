// Small additions to quadsmc/core/so3.h that the estimators need: the right Jacobian
// of SO(3) and the quaternion exponential.
#pragma once

#include <cmath>

#include <Eigen/Geometry>

#include "quadsmc/core/so3.h"

namespace quadsmc::estimation {

/// Right Jacobian of SO(3): Exp(phi + d) = Exp(phi) Exp(J_r(phi) d) + O(|d|^2).
///   J_r = I - (1 - cos t)/t^2 hat(phi) + (t - sin t)/t^3 hat(phi)^2,  t = |phi|
/// with the Taylor series below |phi| = 1e-4 (Chirikjian 2011, vol. 2, eq. 10.86).
inline Mat3d RightJacobianSO3(const Vec3d& phi) {
  const double t2 = phi.squaredNorm();
  const Mat3d K = Hat(phi);
  double a;  // (1 - cos t)/t^2
  double b;  // (t - sin t)/t^3
  if (t2 < 1e-8) {
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    const double t = std::sqrt(t2);
    a = (1.0 - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  return Mat3d::Identity() - a * K + b * K * K;
}

/// Unit quaternion of the rotation vector phi [rad] (Hamilton, body-to-world
/// composition q_WB * Exp(phi) applies phi in B).
inline Eigen::Quaterniond QuaternionExp(const Vec3d& phi) {
  const double t2 = phi.squaredNorm();
  double c;  // cos(t/2)
  double s;  // sin(t/2)/t
  if (t2 < 1e-8) {
    c = 1.0 - t2 / 8.0;
    s = 0.5 - t2 / 48.0;
  } else {
    const double t = std::sqrt(t2);
    c = std::cos(0.5 * t);
    s = std::sin(0.5 * t) / t;
  }
  return Eigen::Quaterniond(c, s * phi.x(), s * phi.y(), s * phi.z());
}

}  // namespace quadsmc::estimation
