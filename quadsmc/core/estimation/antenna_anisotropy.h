// The UWB tag antenna's direction-dependent range bias, as `quadsmc calibrate`
// estimates it (docs/calibration.md, "Antenna anisotropy") and as the range
// sensor model and the EKF apply it:
//   bias(u_T) = c . Y2(u_T),
// u_T the unit vector from the tag to the anchor in the body frame B (the
// antenna is fixed in B), Y2 the five real spherical harmonics of degree 2,
// each scaled to a mean square of 1 over the sphere (so |c| is the RMS of the
// field over all directions). Degrees 0 and 1 are not in the field: they are
// the constant range bias and, to first order, the tag's lever arm.
#pragma once

#include <Eigen/Core>

namespace quadsmc::estimation {

/// Number of real spherical harmonics of degree 2.
inline constexpr int kAnisotropyTerms = 5;
/// Coefficients c of the field [m], in the order of Degree2Harmonics.
using AnisotropyCoefficients = Eigen::Matrix<double, kAnisotropyTerms, 1>;

/// The five real degree-2 harmonics at the unit vector u, normalised to a
/// mean square of 1 over the sphere, in this order: sqrt(15) x y,
/// sqrt(15) y z, sqrt(5)/2 (3 z^2 - 1), sqrt(15) x z, sqrt(15)/2 (x^2 - y^2).
/// The space they span is closed under rotations. Templated for automatic
/// differentiation.
template <typename T>
Eigen::Matrix<T, kAnisotropyTerms, 1> Degree2Harmonics(const Eigen::Matrix<T, 3, 1>& u) {
  const double k15 = 3.872983346207417;  // sqrt(15)
  const double k5 = 2.23606797749979;    // sqrt(5)
  Eigen::Matrix<T, kAnisotropyTerms, 1> f;
  f << k15 * u.x() * u.y(), k15 * u.y() * u.z(), 0.5 * k5 * (3.0 * u.z() * u.z() - T(1)), k15 * u.x() * u.z(),
      0.5 * k15 * (u.x() * u.x() - u.y() * u.y());
  return f;
}

/// The tag field's range bias [m] for the unit vector u_T_B from the tag to
/// the anchor in B.
inline double TagAnisotropyBias(const AnisotropyCoefficients& c_m, const Eigen::Vector3d& u_T_B) {
  return c_m.dot(Degree2Harmonics<double>(u_T_B));
}

}  // namespace quadsmc::estimation
