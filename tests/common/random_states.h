// Seeded random states and the paper's vehicle and nominal model, shared by the core tests.
#pragma once

#include <random>

#include "quadsmc/core/controller_types.h"
#include "quadsmc/core/so3.h"
#include "quadsmc/core/vehicle.h"

namespace quadsmc::test {

/// A rotation by a uniform angle in [0, max_angle] about a uniformly random axis.
inline Mat3d RandomRotation(std::mt19937_64& rng, double max_angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> a(0.0, max_angle);
  return ExpSO3<double>(a(rng) * Vec3d(n(rng), n(rng), n(rng)).normalized());
}

/// Each component uniform in [-scale, scale].
inline Vec3d RandomVec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Vec3d(u(rng), u(rng), u(rng));
}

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
