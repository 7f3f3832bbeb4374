// Vehicle identification (quadsmc/calibration/vehicle_identification.h) on
// simulated flights with known truth: a 60 s excitation flight of a vehicle
// unlike the built-in ones, with the paper's IMU noise and turn-on biases and
// motion-capture pose noise; a hover-only flight whose unexcited parameters
// must be flagged, not returned as confident numbers; and the `calibrate`
// command end to end (the vehicle file it writes is read back and flown).
#include "quadsmc/calibration/vehicle_identification.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "apps/calibrate_run.h"
#include "quadsmc/calibration/vehicle_excitation_log.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"

namespace quadsmc::calibration {
namespace {

namespace fs = std::filesystem;

// 1.3 kg, 0.17 m arm, an asymmetric inertia with a product term, an
// anisotropic rotor drag (body frame; d_x != d_y, d_z small, as rotor drag is)
// and a yaw coefficient that none of the data/vehicles files has.
VehicleParams UsersVehicle() {
  VehicleParams v;
  v.name = "users_quad";
  v.mass_kg = 1.3;
  v.arm_length_m = 0.17;
  v.inertia_B_kgm2 << 0.021, 0.0008, 0.0, 0.0008, 0.026, 0.0, 0.0, 0.0, 0.041;
  v.rotor_drag_B_Ns_per_m = Vec3d(0.40, 0.30, 0.15);
  v.yaw_moment_per_thrust_m = 0.013;
  // Real motors: thrust 0.1-7 N each (thrust-to-weight 2.2), so the log never
  // holds a negative thrust command.
  v.motor_limits_enabled = true;
  v.motor_thrust_min_N = 0.1;
  v.motor_thrust_max_N = 7.0;
  return v;
}

const Vec3d kComOffset_B_m(0.008, -0.005, 0.0);

double RelErr(double est, double truth) { return std::abs(est - truth) / std::abs(truth); }

class VehicleIdentificationTest : public ::testing::Test {
 protected:
  // One 60 s flight and one 30 s hover for the whole suite (each ~1 s to simulate).
  static void SetUpTestSuite() {
    ExcitationLogOptions o;
    o.com_offset_B_m = kComOffset_B_m;
    excitation_ = new ExcitationFlight(SimulateExcitationFlight(UsersVehicle(), o));
    ExcitationLogOptions h;
    h.hover_only = true;
    h.duration_s = 30.0;
    hover_ = new ExcitationFlight(SimulateExcitationFlight(UsersVehicle(), h));
  }
  static void TearDownTestSuite() {
    delete excitation_;
    delete hover_;
  }
  static ExcitationFlight* excitation_;
  static ExcitationFlight* hover_;
};
ExcitationFlight* VehicleIdentificationTest::excitation_ = nullptr;
ExcitationFlight* VehicleIdentificationTest::hover_ = nullptr;

TEST_F(VehicleIdentificationTest, ExcitationFlightMeetsTheTargets) {
  // GIVEN a 60 s excitation flight with IMU noise, turn-on biases and pose noise
  ASSERT_FALSE(excitation_->diverged);
  const VehicleParams truth = UsersVehicle();
  // WHEN the vehicle is identified with the default options
  const VehicleIdentification id = RunVehicleIdentification(excitation_->log);
  // THEN the targets of docs/calibration.md hold: thrust gain 1 %, inertia diagonal 5 %, drag 20 %
  EXPECT_LT(RelErr(id.Find("thrust_gain_per_kg")->estimate, 1.0 / truth.mass_kg), 0.01);
  EXPECT_LT(RelErr(id.vehicle.mass_kg, truth.mass_kg), 0.01);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(RelErr(id.vehicle.inertia_B_kgm2(i, i), truth.inertia_B_kgm2(i, i)), 0.05) << i;
    EXPECT_LT(RelErr(id.vehicle.rotor_drag_B_Ns_per_m[i], truth.rotor_drag_B_Ns_per_m[i]), 0.20) << i;
  }
  // and the rest is found too: the product J_xy to 25 % of itself (it is 3 % of
  // J_xx), k_Q to 2 %, the centre of mass to 1 mm (a 1 mm offset is a 0.013 N m
  // moment at hover, 2 % of the largest roll moment flown), and no motor lag
  // (the simulated motors have none) beyond 2 ms.
  EXPECT_LT(std::abs(id.vehicle.inertia_B_kgm2(0, 1) - 0.0008), 0.0002);
  EXPECT_LT(RelErr(id.vehicle.yaw_moment_per_thrust_m, truth.yaw_moment_per_thrust_m), 0.02);
  EXPECT_LT((id.com_offset_B_m - kComOffset_B_m).norm(), 0.001);
  EXPECT_LT(std::abs(id.motor_time_constant_s), 0.002);
  // One drag model per fit: the rotor drag; the world-frame K stays 0.
  EXPECT_EQ(id.vehicle.drag_Ns_per_m, Vec3d::Zero());
  for (const auto& p : id.parameters) EXPECT_EQ(p.status, "excited") << p.name;
  EXPECT_TRUE(id.warnings.empty()) << id.report_markdown;
}

TEST_F(VehicleIdentificationTest, HoverOnlyFlagsTheUnexcitedParameters) {
  // GIVEN a hover: no speed (drag), no moments to speak of (inertia, k_Q), no
  // command changes (motor lag)
  ASSERT_FALSE(hover_->diverged);
  const VehicleParams truth = UsersVehicle();
  const VehicleIdentification id = RunVehicleIdentification(hover_->log);
  // THEN those are reported at their prior, with a warning each
  for (const char* name :
       {"rotor_drag_x_Ns_per_m", "rotor_drag_y_Ns_per_m", "rotor_drag_z_Ns_per_m", "inertia_xx_kgm2", "inertia_yy_kgm2",
        "inertia_zz_kgm2", "inertia_xy_kgm2", "yaw_moment_per_thrust_m", "motor_time_constant_s"}) {
    ASSERT_NE(id.Find(name), nullptr) << name;
    EXPECT_EQ(id.Find(name)->status, "at prior") << name;
    bool warned = false;
    for (const auto& w : id.warnings) warned = warned || w.rfind(name, 0) == 0;
    EXPECT_TRUE(warned) << name;
  }
  // AND what it does claim is honest: every estimate not at its prior lies
  // within 4 sigma of the truth (no confident nonsense).
  const auto check = [&](const std::string& name, double true_value) {
    const IdentifiedParameter* p = id.Find(name);
    ASSERT_NE(p, nullptr);
    if (p->status == "at prior") return;
    EXPECT_LT(std::abs(p->estimate - true_value), 4.0 * p->sigma) << name << " " << p->estimate << " +- " << p->sigma;
  };
  check("mass_kg", truth.mass_kg);
  check("com_x_m", 0.0);
  check("com_y_m", 0.0);
}

TEST(VehicleIdentificationDragFrameTest, WorldFrameDragOfEquationThreeWhenAsked) {
  // GIVEN a vehicle whose drag is the world-frame K of eq. (3), anisotropic
  VehicleParams truth = UsersVehicle();
  truth.rotor_drag_B_Ns_per_m.setZero();
  truth.drag_Ns_per_m = Vec3d(0.15, 0.20, 0.30);
  const ExcitationFlight flight = SimulateExcitationFlight(truth, {});
  ASSERT_FALSE(flight.diverged);
  // WHEN it is identified with the world-frame drag model
  VehicleIdOptions o;
  o.drag_in_body_frame = false;
  const VehicleIdentification id = RunVehicleIdentification(flight.log, o);
  // THEN K is found to the 20 % target of docs/calibration.md, into drag_Ns_per_m, and no rotor drag is written
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(RelErr(id.vehicle.drag_Ns_per_m[i], truth.drag_Ns_per_m[i]), 0.20) << i;
    EXPECT_EQ(id.Find(std::string("drag_") + "xyz"[i] + "_Ns_per_m")->status, "excited") << i;
  }
  EXPECT_EQ(id.vehicle.rotor_drag_B_Ns_per_m, Vec3d::Zero());
  EXPECT_LT(RelErr(id.vehicle.mass_kg, truth.mass_kg), 0.01);
}

class CalibrateVehicleCommandTest : public VehicleIdentificationTest {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("quadsmc_vehicle_id_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    io::WriteFlightLog(excitation_->log, (dir_ / "log").string());
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CalibrateVehicleCommandTest, WritesAVehicleFileTheSimulatorFlies) {
  apps::CalibrateOptions o;
  o.log_dir = (dir_ / "log").string();
  o.out_path = (dir_ / "out" / "vehicle.yaml").string();
  const apps::CalibrateSummary s = apps::RunCalibrate(o);
  EXPECT_EQ(s.method, "vehicle");  // auto: motors.csv + imu.csv + truth.csv
  ASSERT_TRUE(fs::exists(s.report_path));
  VehicleParams v = io::ReadVehicle(o.out_path);
  const VehicleParams truth = UsersVehicle();
  EXPECT_LT(RelErr(v.mass_kg, truth.mass_kg), 0.01);
  EXPECT_EQ(v.arm_length_m, truth.arm_length_m);
  // The simulator flies the identified vehicle as it flies the true one: on the
  // excitation manoeuvre the tracking errors agree to 10 % (the parameters
  // differ by < 1 % in mass and inertia and a few % in drag). Motor limits are
  // not identified (the file says so): the user's limits are set by hand.
  EXPECT_FALSE(v.motor_limits_enabled);
  v.motor_limits_enabled = truth.motor_limits_enabled;
  v.motor_thrust_min_N = truth.motor_thrust_min_N;
  v.motor_thrust_max_N = truth.motor_thrust_max_N;
  Scenario with_truth = ExcitationScenario(truth, {});
  Scenario with_identified = ExcitationScenario(v, {});
  with_truth.state = with_identified.state = StateSource::kTrue;
  const SimulationResult a = Simulate(with_truth), b = Simulate(with_identified);
  ASSERT_FALSE(a.diverged);
  ASSERT_FALSE(b.diverged);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(RelErr(b.metrics.position[i].rms_last_half, a.metrics.position[i].rms_last_half), 0.1) << i;
  }
}

TEST_F(CalibrateVehicleCommandTest, BadMotorCommandsWriteNothing) {
  apps::CalibrateOptions o;
  o.log_dir = (dir_ / "log").string();
  o.out_path = (dir_ / "out" / "vehicle.yaml").string();
  o.method = "vehicle";
  {
    std::ofstream bad(dir_ / "log" / "motors.csv");
    bad << "t,T1,T2,T3\n0,1,1,1\n";
  }
  try {
    apps::RunCalibrate(o);
    ADD_FAILURE() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(fs::path(e.file()).filename(), "motors.csv");
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.field(), "T4");
  }
  fs::remove(dir_ / "log" / "motors.csv");
  try {
    apps::RunCalibrate(o);
    ADD_FAILURE() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(fs::path(e.file()).filename(), "motors.csv");
    EXPECT_NE(std::string(e.what()).find("motor commands"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// The users' vehicle with motors that lag their command by tau (first order on
// thrust, as docs/simulation.md models them).
VehicleParams LaggedUsersVehicle(double tau_s) {
  VehicleParams v = UsersVehicle();
  v.name = "users_quad_lagged";
  v.motor_dynamics.time_constant_s = tau_s;
  return v;
}

TEST(VehicleIdentificationLagTest, MotorTimeConstantOfALaggedTruth) {
  for (const double tau : {0.02, 0.04}) {
    // GIVEN a 60 s excitation flight whose motors lag the logged commands by tau
    const VehicleParams truth = LaggedUsersVehicle(tau);
    ExcitationLogOptions o;
    o.seed = 2;
    const ExcitationFlight flight = SimulateExcitationFlight(truth, o);
    ASSERT_FALSE(flight.diverged) << tau;
    // WHEN the vehicle is identified
    const VehicleIdentification id = RunVehicleIdentification(flight.log);
    // THEN tau is found within 5 % (1-2 ms), and within 4 of its own sigmas.
    // 5 %: the moment a lag error leaves unexplained is dtau dM/dt; on this
    // flight's command rates that is below the residual spread of the fit,
    // and a tuner that varies the lag by +-20 % (a motor's spin-up and
    // spin-down differ by 2x) would not notice it.
    const IdentifiedParameter* p = id.Find("motor_time_constant_s");
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(p->status, "excited") << tau;
    EXPECT_LT(RelErr(id.motor_time_constant_s, tau), 0.05) << tau << ": " << id.motor_time_constant_s;
    EXPECT_LT(std::abs(id.motor_time_constant_s - tau), 4.0 * p->sigma) << tau << " +- " << p->sigma;
    EXPECT_TRUE(id.motor_time_constant_resolved);
    EXPECT_EQ(id.vehicle.motor_dynamics.time_constant_s, id.motor_time_constant_s);
    // AND the lag no longer biases the rest: the documented targets still hold.
    EXPECT_LT(RelErr(id.vehicle.mass_kg, truth.mass_kg), 0.01) << tau;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(RelErr(id.vehicle.inertia_B_kgm2(i, i), truth.inertia_B_kgm2(i, i)), 0.05) << tau << " " << i;
      EXPECT_LT(RelErr(id.vehicle.rotor_drag_B_Ns_per_m[i], truth.rotor_drag_B_Ns_per_m[i]), 0.20) << tau << " " << i;
    }
    EXPECT_TRUE(id.warnings.empty()) << id.report_markdown;
  }
}

TEST(VehicleIdentificationLagTest, ComputationDelayIsNotInTheIdentifiedLag) {
  // GIVEN motors lagging by 30 ms behind a controller that acts 3 periods (3 ms) after it samples;
  // the log stamps each command when it reaches the ESCs (after the delay)
  VehicleParams truth = LaggedUsersVehicle(0.03);
  truth.computation_delay_periods = 3;
  const ExcitationFlight flight = SimulateExcitationFlight(truth, {});
  ASSERT_FALSE(flight.diverged);
  // WHEN the vehicle is identified
  const VehicleIdentification id = RunVehicleIdentification(flight.log);
  // THEN tau is the motors' 30 ms, not 33 ms: 1.2 ms is 5 of the ~0.25 ms sigmas of this flight
  // (docs/calibration.md) and well short of the 3 ms the delay would add
  EXPECT_LT(std::abs(id.motor_time_constant_s - 0.03), 0.0012) << id.motor_time_constant_s;
  EXPECT_LT(RelErr(id.vehicle.mass_kg, truth.mass_kg), 0.01);
}

TEST(VehicleIdentificationLagTest, HoverCannotResolveTheLagAndSaysSo) {
  // GIVEN a hover of a vehicle whose motors lag by 30 ms: the commands barely change
  ExcitationLogOptions h;
  h.hover_only = true;
  h.duration_s = 30.0;
  const ExcitationFlight flight = SimulateExcitationFlight(LaggedUsersVehicle(0.03), h);
  ASSERT_FALSE(flight.diverged);
  const VehicleIdentification id = RunVehicleIdentification(flight.log);
  // THEN the lag is not claimed: not excited, no lag in the vehicle, a warning naming it
  EXPECT_NE(id.Find("motor_time_constant_s")->status, "excited");
  EXPECT_FALSE(id.motor_time_constant_resolved);
  EXPECT_EQ(id.vehicle.motor_dynamics.time_constant_s, 0.0);
  bool warned = false;
  for (const auto& w : id.warnings)
    warned = warned || w.find("motor time constant is not resolved") != std::string::npos;
  EXPECT_TRUE(warned) << id.report_markdown;
}

}  // namespace
}  // namespace quadsmc::calibration
