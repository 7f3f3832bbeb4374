// The data steps of the vehicle identification on inputs whose answers are
// known in closed form: the exactly lagged commands of a thrust step, the
// windows a pose gap removes, and the motor-lag linearisation of the commands.
#include "quadsmc/calibration/vehicle_identification_windows.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace quadsmc::calibration {
namespace {

constexpr double kPeriodS = 0.01;  // 100 Hz commands, IMU and pose

// A thrust step from 1 N to 2 N on every motor at t = 1 s, held commands over [0, 2] s.
std::vector<io::MotorCommand> ThrustStep() {
  std::vector<io::MotorCommand> c;
  for (int k = 0; k <= 200; ++k) c.push_back({k * kPeriodS, Eigen::Vector4d::Constant(k < 100 ? 1.0 : 2.0)});
  return c;
}

TEST(VehicleIdentificationWindows, LaggedCommandsAreTheExactMeansOfTheFirstOrderResponse) {
  // GIVEN the step and a 30 ms lag: T_app(t) = 2 - exp(-(t - 1) / tau) after the step, 1 before
  const double tau = 0.03;
  const std::vector<io::MotorCommand> c = ThrustStep();
  // WHEN the commands are lagged
  const std::vector<io::MotorCommand> lagged = LaggedCommands(c, kPeriodS, tau);
  // THEN each hold interval carries the mean of the closed-form response over it
  ASSERT_EQ(lagged.size(), c.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double a = c[k].t_s - 1.0, b = a + kPeriodS;
    const double mean = a < 0.0 ? 1.0 : 2.0 - tau * (std::exp(-a / tau) - std::exp(-b / tau)) / kPeriodS;
    // 1e-12 N: a few roundings of O(1) thrusts (the recursion carries the state exactly)
    EXPECT_NEAR(lagged[k].thrust_N[0], mean, 1e-12) << k;
    EXPECT_EQ(lagged[k].thrust_N[3], lagged[k].thrust_N[0]) << k;
  }
}

TEST(VehicleIdentificationWindows, HeldCommandsIntegrateTheHoldExactly) {
  const std::vector<io::MotorCommand> c = ThrustStep();
  const HeldCommands held(c);
  EXPECT_NEAR(held.period(), kPeriodS, 1e-15);  // the rounding of t = k * 0.01
  // 1 N over [0, 1) and 2 N over [1, 2.01): the integrals are piecewise linear in t
  // (1e-12 N s: the sum of 200 intervals' roundings).
  EXPECT_NEAR(held.Cumulative(0.5)[1], 0.5, 1e-12);
  EXPECT_NEAR(held.Cumulative(1.5)[1], 1.0 + 2.0 * 0.5, 1e-12);
  EXPECT_NEAR(held.Mean(0.9, 1.1)[2], 1.5, 1e-12);
  EXPECT_TRUE(held.Covers(0.0, 2.01));
  EXPECT_FALSE(held.Covers(0.0, 2.02));
}

// A level, resting vehicle sampled at 100 Hz for 2 s, moving at 0.1 m/s along
// x, its pose with a 0.2 s gap; split into windows of 5 samples.
class RestingFlight : public testing::Test {
 protected:
  RestingFlight() {
    for (int k = 0; k <= 200; ++k) {
      const double t = k * kPeriodS;
      imu_.push_back({t, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)});
      if (t < 0.9 || t > 1.1) truth_.push_back({t, Eigen::Vector3d(0.1 * t, 0, 1), Eigen::Quaterniond::Identity()});
    }
    o_.window_s = 0.05;
    log_.imu = imu_;
    log_.truth = truth_;
  }

  std::vector<io::ImuSample> imu_;
  std::vector<io::TruthPose> truth_;
  const std::vector<io::MotorCommand> motors_ = ThrustStep();
  const HeldCommands cmd_{motors_};
  VehicleIdOptions o_;
  io::FlightLog log_;
};

TEST_F(RestingFlight, WindowsOverAPoseGapAreDroppedAndTheRestKeepTheMotion) {
  // GIVEN the resting flight
  const TruthInterpolator pose(truth_, 0.05);
  const WindowSampling s = MeasureSampling(log_, cmd_, o_, "<log>");
  ASSERT_EQ(s.n, 5);
  EXPECT_NEAR(s.h_s, 2.0 * kPeriodS, 1e-15);  // +-2 pose periods (t = k * 0.01 rounded)
  // WHEN the IMU is split into windows
  const IdentificationWindows w = BuildWindows(imu_, cmd_, pose, s, o_);
  // THEN every window is kept or dropped, and those near the gap (the velocity needs the
  // pose +-h beyond it) or beyond the commands' ends are the dropped ones
  EXPECT_EQ(w.force.size(), w.moment.size());
  EXPECT_EQ(static_cast<int>(w.force.size()) + w.dropped, 39);  // windows i = 0, 5, ..., 190
  EXPECT_GE(w.dropped, 5);  // the 0.2 s gap, +-h, overlaps at least 5 windows of 0.05 s
  for (const ForceWindow& fw : w.force) {
    EXPECT_FALSE(fw.t1 > 0.9 - s.h_s && fw.t0 < 1.1 + s.h_s) << fw.t0;
    // the pose's velocity is exact for a straight line (1e-12 m/s: position rounding / 2h)
    EXPECT_NEAR(fw.v_mean[0], 0.1, 1e-12) << fw.t0;
    EXPECT_NEAR(fw.a_mean[2], 9.81, 1e-12) << fw.t0;
  }
}

TEST_F(RestingFlight, LinearisedCommandsReproduceTheLaggedMeansAtTheLinearisationPoint) {
  // GIVEN the windows of the resting flight around the thrust step
  const TruthInterpolator pose(truth_, 0.05);
  const WindowSampling s = MeasureSampling(log_, cmd_, o_, "<log>");
  IdentificationWindows w = BuildWindows(imu_, cmd_, pose, s, o_);
  ASSERT_FALSE(w.force.empty());
  // WHEN linearised around tau0 = 20 ms
  const double tau0 = 0.02;
  LineariseCommands(cmd_, motors_, s.smooth_s, tau0, w);
  // THEN mean - tau0 rate is the window mean of the exactly lagged commands
  const std::vector<io::MotorCommand> lagged = LaggedCommands(motors_, cmd_.period(), tau0);
  const HeldCommands exact(lagged);
  for (const ForceWindow& fw : w.force) {
    // 1e-9 N: the slope is a central difference over +-50 us, its rounding ~1e-16 / 1e-4 times tau0
    EXPECT_NEAR(fw.u_mean - tau0 * fw.u_rate, exact.Mean(fw.t0, fw.t1).sum(), 1e-9) << fw.t0;
  }
  // AND at tau0 = 0 the first-order form: before the step nothing changes (rate 0)
  LineariseCommands(cmd_, motors_, s.smooth_s, 0.0, w);
  EXPECT_DOUBLE_EQ(w.force.front().u_rate, 0.0);
  EXPECT_DOUBLE_EQ(w.force.front().u_mean, 4.0);
}

}  // namespace
}  // namespace quadsmc::calibration
