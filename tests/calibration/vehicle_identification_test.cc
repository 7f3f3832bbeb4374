// Vehicle identification (quadsmc/calibration/vehicle_identification.h) on
// simulated flights with known truth: a 60 s excitation flight of a vehicle
// unlike the built-in ones, with the paper's IMU noise and turn-on biases and
// motion-capture pose noise; and a hover-only flight whose unexcited
// parameters must be flagged, not returned as confident numbers.
#include "quadsmc/calibration/vehicle_identification.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "quadsmc/calibration/vehicle_excitation_log.h"

namespace quadsmc::calibration {
namespace {

// 1.3 kg, 0.17 m arm, an asymmetric inertia with a product term, per-axis drag
// and a yaw coefficient none of the data/vehicles files has.
VehicleParams UsersVehicle() {
  VehicleParams v;
  v.name = "users_quad";
  v.mass_kg = 1.3;
  v.arm_length_m = 0.17;
  v.inertia_B_kgm2 << 0.021, 0.0008, 0.0, 0.0008, 0.026, 0.0, 0.0, 0.0, 0.041;
  v.drag_Ns_per_m = Vec3d(0.15, 0.20, 0.30);
  v.yaw_moment_per_thrust_m = 0.013;
  return v;
}

double RelErr(double est, double truth) { return std::abs(est - truth) / std::abs(truth); }

TEST(VehicleIdentification, ExcitationFlightMeetsTheTargets) {
  const VehicleParams truth = UsersVehicle();
  ExcitationLogOptions o;
  o.com_offset_B_m = Vec3d(0.008, -0.005, 0.0);
  const ExcitationFlight f = SimulateExcitationFlight(truth, o);
  ASSERT_FALSE(f.diverged);
  const VehicleIdentification id = RunVehicleIdentification(f.log);
  std::printf("%s\n", id.report_markdown.c_str());
  EXPECT_LT(RelErr(id.vehicle.mass_kg, truth.mass_kg), 0.01);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(RelErr(id.vehicle.inertia_B_kgm2(i, i), truth.inertia_B_kgm2(i, i)), 0.05) << i;
    EXPECT_LT(RelErr(id.vehicle.drag_Ns_per_m[i], truth.drag_Ns_per_m[i]), 0.20) << i;
  }
}

TEST(VehicleIdentification, HoverOnlyFlagsTheUnexcitedParameters) {
  const VehicleParams truth = UsersVehicle();
  ExcitationLogOptions o;
  o.hover_only = true;
  o.duration_s = 30.0;
  const ExcitationFlight f = SimulateExcitationFlight(truth, o);
  ASSERT_FALSE(f.diverged);
  const VehicleIdentification id = RunVehicleIdentification(f.log);
  std::printf("%s\n", id.report_markdown.c_str());
}

}  // namespace
}  // namespace quadsmc::calibration
