// Seeded random draws, random states and the paper's vehicle and nominal model, shared by the tests.
//
// Every draw goes through estimation::Rng, whose numbers are fixed by its own code rather
// than by the standard library, so a seeded test runs on the same inputs on any machine.
// The helpers draw the components one statement at a time: the order in which a
// constructor's arguments are evaluated is unspecified, so Vec3d(f(rng), f(rng), f(rng))
// may take the draws in another order under another compiler.
#pragma once

#include "quadsmc/core/controller_types.h"
#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/so3.h"
#include "quadsmc/core/vehicle.h"

namespace quadsmc::test {

/// Uniform on [lo, hi).
inline double UniformIn(estimation::Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.Uniform(); }

/// Normal with mean 0 and standard deviation sigma.
inline double NormalWith(estimation::Rng& rng, double sigma) { return sigma * rng.Normal(); }

/// Each component uniform on [lo, hi), drawn in the order x, y, z.
inline Vec3d UniformVec3(estimation::Rng& rng, double lo, double hi) {
  const double x = UniformIn(rng, lo, hi);
  const double y = UniformIn(rng, lo, hi);
  const double z = UniformIn(rng, lo, hi);
  return Vec3d(x, y, z);
}

/// Each component standard normal, drawn in the order x, y, z.
inline Vec3d NormalVec3(estimation::Rng& rng) {
  const double x = rng.Normal();
  const double y = rng.Normal();
  const double z = rng.Normal();
  return Vec3d(x, y, z);
}

/// A fixed-size Eigen matrix or vector with each entry uniform on [lo, hi), drawn in storage
/// order: in place of Eigen's Random(), which draws from std::rand.
template <typename Matrix>
Matrix UniformMatrix(estimation::Rng& rng, double lo, double hi) {
  Matrix m;
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = UniformIn(rng, lo, hi);
  return m;
}

/// A rotation by a uniform angle in [0, max_angle) about a uniformly random axis.
inline Mat3d RandomRotation(estimation::Rng& rng, double max_angle) {
  const Vec3d axis = NormalVec3(rng).normalized();
  return ExpSO3<double>(UniformIn(rng, 0.0, max_angle) * axis);
}

/// Each component uniform in [-scale, scale).
inline Vec3d RandomVec(estimation::Rng& rng, double scale) { return UniformVec3(rng, -scale, scale); }

/// The Table 1 vehicle as the controllers model it (2 kg, J = diag(1.25, 1.25, 2.5) kg m^2).
inline NominalModel PaperModel() {
  return NominalModel{2.0, Vec3d(1.25, 1.25, 2.5).asDiagonal(), Vec3d::Constant(0.012), 9.81};
}

/// The Table 1 vehicle as the plant flies it (no motor limits).
inline VehicleParams PaperVehicle() {
  VehicleParams v;
  v.name = "paper_table1";
  v.mass_kg = 2.0;
  v.arm_length_m = 0.2;
  v.inertia_B_kgm2 = Vec3d(1.25, 1.25, 2.5).asDiagonal();
  v.drag_Ns_per_m = Vec3d::Constant(0.012);
  return v;
}

}  // namespace quadsmc::test
