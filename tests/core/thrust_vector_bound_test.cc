// The bounded thrust command of the outer laws (BoundThrustVector): the set it
// maps into, its rates through the feedforward, and the closed loop with it.
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>

#include <gtest/gtest.h>

#include "quadsmc/core/controller_types.h"
#include "quadsmc/core/desired_attitude.h"
#include "quadsmc/core/pd_controller.h"
#include "quadsmc/core/pid_controller.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/core/smc_controller.h"
#include "quadsmc/core/vehicle.h"
#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

using test::PaperVehicle;

constexpr double kDeg = M_PI / 180.0;

double TiltOf(const Vec3d& A) { return std::atan2(std::hypot(A.x(), A.y()), A.z()); }

ThrustVectorBound Bound(double tilt_deg, double thrust_N) {
  ThrustVectorBound b;
  b.max_tilt_rad = tilt_deg * kDeg;
  b.max_thrust_N = thrust_N;
  return b;
}

// GIVEN random commanded accelerations in every direction (including downward ones)
// WHEN they are bounded to a 35 degree cone and 2.5 g per unit mass
// THEN each lies in the set, keeps its heading, keeps A_z when the length allows, and is
//   left alone when it was already inside; and a second application changes nothing.
TEST(BoundThrustVector, MapsIntoTheConeAndTheBallAndKeepsWhatIsInside) {
  const double m = 2.0, g = 9.81;
  const ThrustVectorBound b = Bound(35.0, 2.5 * m * g);
  const double a_max = b.max_thrust_N / m;
  estimation::Rng rng(7);
  int tilted = 0, shortened = 0, inside = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3d A = test::UniformVec3(rng, -40.0, 40.0);
    const Vec3d B = BoundThrustVector(A, b, m);
    if (!(A.z() > 0.0)) {
      EXPECT_EQ(B, Vec3d::Zero()) << "no thrust direction inside the cone points down";
      continue;
    }
    // Relative 1e-12: a few roundings of tan, one division and one product.
    EXPECT_LE(TiltOf(B), b.max_tilt_rad + 1e-12);
    EXPECT_LE(B.norm(), a_max * (1.0 + 1e-12));
    // Heading (the horizontal direction) is kept: the horizontal parts are parallel.
    EXPECT_NEAR(A.x() * B.y() - A.y() * B.x(), 0.0, 1e-12 * A.squaredNorm());
    EXPECT_GE(A.x() * B.x() + A.y() * B.y(), 0.0);
    const bool in_cone = TiltOf(A) <= b.max_tilt_rad, in_ball = A.norm() <= a_max;
    if (in_cone && in_ball) {
      EXPECT_EQ(B, A) << "a command inside the set is not touched";
      ++inside;
    }
    if (!in_cone) ++tilted;
    if (A.norm() > a_max) ++shortened;
    // The tilt step keeps the vertical component; only the length step may shorten it.
    const Vec3d tilted_only = BoundThrustVector(A, Bound(35.0, std::numeric_limits<double>::infinity()), m);
    EXPECT_EQ(tilted_only.z(), A.z());
    if (tilted_only.norm() <= a_max) {
      EXPECT_EQ(B.z(), A.z());
    }
    // Idempotent (up to the rounding of the length step).
    EXPECT_LT((BoundThrustVector(B, b, m) - B).norm(), 1e-12 * a_max);
  }
  // The sample reaches every branch.
  EXPECT_GT(tilted, 100);
  EXPECT_GT(shortened, 100);
  EXPECT_GT(inside, 10);
}

TEST(BoundThrustVector, TheDefaultBoundsNothingBitForBit) {
  const ThrustVectorBound off;
  EXPECT_FALSE(off.Active());
  for (const Vec3d& A : {Vec3d(100, -3, 0.1), Vec3d(0, 0, -50), Vec3d(1e-300, 0, 9.81)}) {
    EXPECT_EQ(BoundThrustVector(A, off, 2.0), A);
  }
  EXPECT_EQ(ValidateThrustVectorBound(off, "gains.outer."), "");
  EXPECT_NE(ValidateThrustVectorBound(Bound(90.0, 10.0), "gains.outer.").find("max_tilt_deg"), std::string::npos);
  EXPECT_NE(ValidateThrustVectorBound(Bound(30.0, -1.0), "gains.outer.").find("max_thrust_N"), std::string::npos);
}

// Central differences of the bounded feedforward R_WD(t) (as desired_attitude_test does
// for the unbounded one).
struct Rates {
  Vec3d w, dw;
};
Rates NumericalRates(const Trajectory& traj, double t, const ThrustVectorBound& b, double m) {
  const double h = 1e-4;
  const auto R = [&](double s) { return FeedforwardAttitude(traj.Evaluate(s), 9.81, Vec3d::Zero(), b, m).R_WD; };
  const auto w_at = [&](double s) { return Vec3d(LogSO3(R(s - h).transpose() * R(s + h)) / (2.0 * h)); };
  return {w_at(t), (w_at(t + h) - w_at(t - h)) / (2.0 * h)};
}

// GIVEN the paper's helix with a 2 degree cone, so the cone binds all along the path
// WHEN the feedforward rates of the bounded attitude are computed on Taylor numbers
// THEN they match central differences of the bounded R_WD(t), and differ from the unbounded
//   rates (the test would see a feedforward that ignored the bound).
TEST(BoundedFeedforward, RatesMatchFiniteDifferencesOfTheBoundedAttitude) {
  const Trajectory helix = PaperHelix();
  const double m = 2.0;
  for (const ThrustVectorBound& b :
       {Bound(2.0, std::numeric_limits<double>::infinity()), Bound(2.0, 1.001 * m * 9.81)}) {
    for (double t : {0.3, 1.1, 2.7, 3.9, 7.3}) {
      const FlatReference ref = helix.Evaluate(t);
      Vec3d A_ff = ref.a_WD_W;
      A_ff.z() += 9.81;
      ASSERT_GT(TiltOf(A_ff), 3.0 * kDeg) << "the cone must bind at t=" << t;
      const AttitudeReference a = FeedforwardAttitude(ref, 9.81, Vec3d::Zero(), b, m);
      const AttitudeReference unbounded = FeedforwardAttitude(ref, 9.81, Vec3d::Zero());
      EXPECT_NEAR(TiltAngle(a.R_WD), 2.0 * kDeg, 1e-12);
      const Rates fd = NumericalRates(helix, t, b, m);
      // Central differences with h = 1e-4: truncation ~h^2 |d3R| ~ 1e-7, the nested
      // difference of w adds round-off ~eps/h^2 ~ 1e-8 (as for the unbounded rates).
      EXPECT_LT((a.w_WD_D - fd.w).norm(), 1e-6) << "t=" << t;
      EXPECT_LT((a.dw_WD_D - fd.dw).norm(), 1e-5) << "t=" << t;
      EXPECT_GT((a.dw_WD_D - unbounded.dw_WD_D).norm(), 1e-3) << "t=" << t;
    }
  }
}

Scenario FarHover(const ControllerGains& gains, double duration_s) {
  Scenario s;
  s.vehicle = PaperVehicle();
  HoverStepTrajectory h;
  h.p0_W = h.p1_W = Vec3d(0, 0, 1);
  s.trajectory = Trajectory(h);
  // 5 m off: every law's first command asks for far more than 35 degrees of tilt.
  s.initial_state.p_WB = Vec3d(4, -3, 1);
  s.gains = gains;
  s.duration_s = duration_s;
  return s;
}

template <class Law>
Vec3d CommandedAcceleration(const Law& law, const RigidBodyState& x, const FlatReference& ref) {
  if constexpr (std::is_same_v<Law, PidController>) {
    return law.ComputeOuter(x, ref, PidIntegralState{}, false).force_W_N / law.model().mass_kg;
  } else {
    return law.ComputeOuter(x, ref, false).force_W_N / law.model().mass_kg;
  }
}

// GIVEN a hover 5 m from the reference under SMC, PD and PID, bounded at 35 degrees and 2.5 m g
// WHEN the cascade flies it (the bound acts for the first seconds, then lets go)
// THEN the thrust never exceeds the bound, the commanded tilt along the run stays in the cone,
//   the vehicle settles on the reference, and the unbounded law flew past the cone.
TEST(BoundedCascade, AStepThatSaturatesThenRecovers) {
  const NominalModel model = NominalModelOf(PaperVehicle());
  const ThrustVectorBound b = Bound(35.0, 2.5 * model.mass_kg * model.gravity_mps2);
  SmcGains smc;
  smc.outer.thrust_bound = b;
  PdGains pd;
  pd.thrust_bound = b;
  PidGains pid;
  pid.thrust_bound = b;
  for (const ControllerGains& gains : {ControllerGains{smc}, ControllerGains{pd}, ControllerGains{pid}}) {
    const std::string name = std::holds_alternative<SmcGains>(gains)  ? "smc"
                             : std::holds_alternative<PdGains>(gains) ? "pd"
                                                                      : "pid";
    SimulationOptions o;
    o.record_log = true;
    o.log_rate_hz = 100.0;
    const Scenario sc = FarHover(gains, 20.0);
    const SimulationResult r = Simulate(sc, o);
    ASSERT_FALSE(r.diverged) << name << ": " << r.divergence_reason;
    int bound_acted = 0;
    for (const LogRow& row : r.log) {
      // T = F_d . b3 <= |F_d| <= max_thrust_N (no motor limits on this vehicle); 1e-9 relative
      // covers the rounding of the scaling.
      EXPECT_LE(row.u[0], b.max_thrust_N * (1.0 + 1e-9)) << name << " t=" << row.t_s;
      RigidBodyState x;
      x.p_WB = row.p_WB;
      x.v_WB_W = row.v_WB_W;
      x.R_WB = Eigen::Quaterniond(row.q_WB[0], row.q_WB[1], row.q_WB[2], row.q_WB[3]).toRotationMatrix();
      const FlatReference ref = sc.trajectory.Evaluate(row.t_s);
      const Vec3d A = std::visit(
          [&](const auto& g) -> Vec3d {
            using G = std::decay_t<decltype(g)>;
            if constexpr (std::is_same_v<G, SmcGains>) return CommandedAcceleration(SmcController(g, model), x, ref);
            if constexpr (std::is_same_v<G, PdGains>) return CommandedAcceleration(PdController(g, model), x, ref);
            if constexpr (std::is_same_v<G, PidGains>) return CommandedAcceleration(PidController(g, model), x, ref);
          },
          gains);
      if (A.z() > 0.0) {
        EXPECT_LE(TiltOf(A), b.max_tilt_rad + 1e-12) << name << " t=" << row.t_s;
      }
      if (std::abs(TiltOf(A) - b.max_tilt_rad) < 1e-9) ++bound_acted;
    }
    EXPECT_GT(bound_acted, 20) << name << ": the cone must have bound for at least 0.2 s";
    // Settled: 1 cm from the reference after 20 s (the slowest closed-loop mode of these
    // gains has a time constant under 2 s once the bound lets go).
    EXPECT_LT((r.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-2) << name;
    EXPECT_LT(TiltAngle(r.final_state.R_WB), 1e-2) << name;
    // The same start unbounded flies more than 5 degrees past the cone (SMC's saturated
    // switching term reaches about 43 degrees, the linear laws more).
    const Scenario free = FarHover(WithThrustBound(gains, ThrustVectorBound{}), 20.0);
    EXPECT_GT(Simulate(free).metrics.max_tilt_rad, b.max_tilt_rad + 5.0 * kDeg) << name;
  }
}

// GIVEN the bounded cascade of each law starting at hover position with the body turned up
//   to 179 degrees
// WHEN it flies 25 s
// THEN it is back on the reference and level: the bound keeps the recovery of the unbounded laws.
TEST(BoundedCascade, RecoversHoverFromAGridOfStartAttitudesIncludingNearInverted) {
  const NominalModel model = NominalModelOf(PaperVehicle());
  const ThrustVectorBound b = Bound(35.0, 2.5 * model.mass_kg * model.gravity_mps2);
  SmcGains smc;
  smc.outer.thrust_bound = b;
  PdGains pd;
  pd.thrust_bound = b;
  PidGains pid;
  pid.thrust_bound = b;
  const Vec3d axes[] = {Vec3d::UnitX(), Vec3d(1, -2, 3).normalized()};
  for (const ControllerGains& gains : {ControllerGains{smc}, ControllerGains{pd}, ControllerGains{pid}}) {
    for (double a : {30.0, 90.0, 150.0, 179.0}) {
      for (const Vec3d& n : axes) {
        Scenario s = FarHover(gains, 25.0);
        s.initial_state.p_WB = Vec3d(0, 0, 1);
        s.initial_state.R_WB = ExpSO3<double>(a * kDeg * n);
        s.divergence.max_tilt_rad = M_PI;
        s.divergence.max_position_error_m = 1e3;
        const SimulationResult r = Simulate(s);
        ASSERT_FALSE(r.diverged) << a << " deg: " << r.divergence_reason;
        // 1 cm and 0.01 rad after 25 s: the fall while inverted is a few metres, then the
        // bounded climb back (at most 1.5 g of net upward acceleration) takes a few seconds.
        EXPECT_LT((r.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-2) << a << " deg";
        EXPECT_LT(TiltAngle(r.final_state.R_WB), 1e-2) << a << " deg";
      }
    }
  }
}

}  // namespace
}  // namespace quadsmc
