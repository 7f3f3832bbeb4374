#include "quadsmc/core/pid_controller.h"

#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <gtest/gtest.h>

#include "quadsmc/core/pd_controller.h"
#include "quadsmc/core/quadrotor_plant.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/core/smc_controller.h"
#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

using test::PaperModel;
using test::PaperVehicle;
using test::RandomRotation;
using test::RandomVec;

PdGains PdPartOf(const PidGains& g) { return PdGains{g.kp, g.kd, g.kR, g.kw, g.thrust_bound}; }

TEST(PidLaw, IsThePdLawPlusTheIntegralTermsAtRandomStates) {
  // GIVEN random states, references and integral states, and a PD law with the same kp, kd, kR, kw
  estimation::Rng rng(41);
  PidGains g;
  g.ki = Vec3d(4, 6, 8);
  g.kI_R = Vec3d(3, 2, 1);
  const NominalModel model = PaperModel();
  const PidController pid(g, model);
  const PdController pd(PdPartOf(g), model);
  const Mat3d& J = model.inertia_B_kgm2;
  for (int i = 0; i < 200; ++i) {
    RigidBodyState x;
    x.p_WB = RandomVec(rng, 2.0);
    x.v_WB_W = RandomVec(rng, 1.0);
    x.R_WB = RandomRotation(rng, 3.0);
    x.w_WB_B = RandomVec(rng, 2.0);
    FlatReference ref;
    ref.p_WD = RandomVec(rng, 2.0);
    ref.v_WD_W = RandomVec(rng, 1.0);
    ref.a_WD_W = RandomVec(rng, 1.0);
    AttitudeReference att{RandomRotation(rng, 3.0), RandomVec(rng, 1.0), RandomVec(rng, 1.0)};
    // With zero integrals the laws coincide (same operations, same order: bit-equal).
    const PidIntegralState zero;
    EXPECT_EQ(pid.ComputeOuter(x, ref, zero, false).force_W_N, pd.ComputeOuter(x, ref, false).force_W_N);
    EXPECT_EQ(pid.ComputeInner(x, att, zero).moment_B_Nm, pd.ComputeInner(x, att).moment_B_Nm);
    // THEN an integral adds exactly -m ki i_x to F_d and -J kI i_R to M (rounding only: 1e-12 relative).
    PidIntegralState in;
    in.i_x_W_ms = RandomVec(rng, 0.3);
    in.i_R_s = RandomVec(rng, 0.3);
    const Vec3d dF = pid.ComputeOuter(x, ref, in, false).force_W_N - pd.ComputeOuter(x, ref, false).force_W_N;
    EXPECT_LT((dF + model.mass_kg * g.ki.cwiseProduct(in.i_x_W_ms)).norm(), 1e-12 * (1.0 + dF.norm()));
    const Vec3d dM = pid.ComputeInner(x, att, in).moment_B_Nm - pd.ComputeInner(x, att).moment_B_Nm;
    EXPECT_LT((dM + J * g.kI_R.cwiseProduct(in.i_R_s)).norm(), 1e-12 * (1.0 + dM.norm()));
  }
}

TEST(PidLaw, IntegralIsAForwardEulerStepBoundedPerAxis) {
  PidGains g;
  g.ki = Vec3d(10, 10, 0);  // z without integral
  g.integral_limit_mps2 = Vec3d(3, 1, 3);
  g.kI_R = Vec3d(2, 0, 2);
  g.integral_limit_R_radps2 = Vec3d(1, 1, 0.01);
  const PidController pid(g, PaperModel());
  RigidBodyState x;
  x.p_WB = Vec3d(0.1, -0.2, 0.3);
  x.R_WB = ExpSO3<double>(Vec3d(0.2, 0.1, 0.05));
  FlatReference ref;
  AttitudeReference att;  // R_WD = I
  PidIntegralState s;
  s = pid.Integrate(x, ref, att, 0.01, s);
  // GIVEN one step: i = dt e, with e_x = p - p_d and Lee's e_R = (R_e - R_e^T)^vee / 2
  EXPECT_DOUBLE_EQ(s.i_x_W_ms.x(), 0.001);
  EXPECT_DOUBLE_EQ(s.i_x_W_ms.y(), -0.002);
  EXPECT_EQ(s.i_x_W_ms.z(), 0.0);  // ki = 0: held at 0
  const Vec3d e_R = 0.5 * VeeOfAntisymmetrised(x.R_WB);
  EXPECT_DOUBLE_EQ(s.i_R_s.x(), 0.01 * e_R.x());
  EXPECT_EQ(s.i_R_s.y(), 0.0);
  // THEN many steps stop at |k i| = limit on every axis, with the error's sign
  for (int k = 0; k < 10000; ++k) s = pid.Integrate(x, ref, att, 0.01, s);
  EXPECT_DOUBLE_EQ(g.ki.x() * s.i_x_W_ms.x(), 3.0);
  EXPECT_DOUBLE_EQ(g.ki.y() * s.i_x_W_ms.y(), -1.0);
  EXPECT_DOUBLE_EQ(g.kI_R.x() * s.i_R_s.x(), 1.0);
  EXPECT_DOUBLE_EQ(g.kI_R.z() * s.i_R_s.z(), 0.01);
  // and a reversed error unwinds at once (no hidden excess beyond the bound).
  x.p_WB.x() = -0.1;
  s = pid.Integrate(x, ref, att, 0.01, s);
  EXPECT_DOUBLE_EQ(s.i_x_W_ms.x(), 0.3 - 0.001);
}

// d/dt e_W along the true motion: the plant under the law's M held, R_WD moving
// with w_d, dw_d (its exact motion to second order), by central differences.
Vec3d RateErrorRate(const PidController& ctrl, const QuadrotorPlant& plant, const RigidBodyState& x,
                    const AttitudeReference& ref, const PidIntegralState& in, const Vec3d& M, double h) {
  PlantInput<double> u;
  u.moment_B_Nm = M;
  const auto e_w_at = [&](double t) {
    boost::numeric::odeint::runge_kutta4<PlantVector> rk4;
    PlantVector xv = Pack(x);
    rk4.do_step([&](const PlantVector& a, PlantVector& d, double) { plant.Derivatives(a, u, d); }, xv, 0.0, t);
    AttitudeReference r = ref;
    r.R_WD = ref.R_WD * ExpSO3<double>(ref.w_WD_D * t + 0.5 * ref.dw_WD_D * t * t);
    r.w_WD_D = ref.w_WD_D + ref.dw_WD_D * t;
    return ctrl.ComputeInner(Unpack(xv), r, in).e_w;
  };
  return (e_w_at(h) - e_w_at(-h)) / (2 * h);
}

TEST(PidInner, MomentLawGivesTheLinearErrorDynamicsAtRandomStates) {
  // GIVEN random attitudes, rates, references and attitude integrals on a full inertia
  estimation::Rng rng(42);
  PidGains g;
  g.kR = Vec3d(50, 40, 30);
  g.kw = Vec3d(15, 12, 10);
  g.kI_R = Vec3d(5, 4, 3);
  const NominalModel model{2.0, (Mat3d() << 0.03, 0.001, 0, 0.001, 0.04, 0.002, 0, 0.002, 0.06).finished(),
                           Vec3d::Zero(), 9.81};
  const PidController ctrl(g, model);
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, Vec3d::Zero(), 9.81));
  for (int i = 0; i < 300; ++i) {
    RigidBodyState x;
    x.R_WB = RandomRotation(rng, 3.0);
    x.w_WB_B = RandomVec(rng, 3.0);
    AttitudeReference ref{RandomRotation(rng, 3.0), RandomVec(rng, 2.0), RandomVec(rng, 2.0)};
    PidIntegralState in;
    in.i_R_s = RandomVec(rng, 0.5);
    const InnerLoopOutput out = ctrl.ComputeInner(x, ref, in);
    const Vec3d de_w = RateErrorRate(ctrl, plant, x, ref, in, out.moment_B_Nm, 1e-4);
    const Vec3d law = -g.kR.cwiseProduct(out.e_R) - g.kw.cwiseProduct(out.e_w) - g.kI_R.cwiseProduct(in.i_R_s);
    // THEN de_W/dt = -kR e_R - kw e_W - kI i_R: central differences at h = 1e-4 err by
    // ~h^2 |d3 e_W| ~ 1e-6 for these O(1)-O(100) signals.
    EXPECT_LT((de_w - law).norm(), 1e-5 * (1.0 + law.norm())) << "state " << i;
    // and e_R moves as Lee's de_R = (tr(R_e) I - R_e^T) e_W / 2 (eq. 23 with epsilon = 1/2).
    const double h = 1e-5;
    const auto e_R_at = [&](double t) {
      AttitudeReference r = ref;
      r.R_WD = ref.R_WD * ExpSO3<double>(ref.w_WD_D * t);
      r.dw_WD_D.setZero();
      RigidBodyState xt = x;
      xt.R_WB = x.R_WB * ExpSO3<double>(x.w_WB_B * t);
      return ctrl.ComputeInner(xt, r, in).e_R;
    };
    const Vec3d fd = (e_R_at(h) - e_R_at(-h)) / (2 * h);
    const Mat3d R_e = ref.R_WD.transpose() * x.R_WB;
    EXPECT_LT((fd - AttitudeErrorRate(R_e, out.e_w, 0.5)).norm(), 1e-7) << "state " << i;
  }
}

TEST(PidOuter, ThrustLawGivesTheLinearErrorDynamicsWhenAttitudeIsTracked) {
  // GIVEN random states, references and position integrals, the body at R_WD (the inner loop's job)
  estimation::Rng rng(43);
  PidGains g;
  g.kp = Vec3d(18, 15, 20);
  g.kd = Vec3d(10, 9, 11);
  g.ki = Vec3d(6, 5, 7);
  const NominalModel model = PaperModel();
  const PidController ctrl(g, model);
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, model.drag_Ns_per_m, 9.81));
  for (int i = 0; i < 300; ++i) {
    RigidBodyState x;
    x.p_WB = RandomVec(rng, 1.0);
    x.v_WB_W = RandomVec(rng, 1.0);
    FlatReference ref;
    ref.p_WD = RandomVec(rng, 1.0);
    ref.v_WD_W = RandomVec(rng, 1.0);
    ref.a_WD_W = RandomVec(rng, 1.0);
    ref.yaw_rad = 0.3 * i;
    PidIntegralState in;
    in.i_x_W_ms = RandomVec(rng, 0.2);
    const OuterLoopOutput out = ctrl.ComputeOuter(x, ref, in);
    x.R_WB = out.attitude.R_WD;
    PlantInput<double> u;
    u.thrust_N = ThrustAlongBodyZ(out.force_W_N, x.R_WB);
    PlantVector dx{};
    plant.Derivatives(Pack(x), u, dx);
    const Vec3d de_v = Vec3d(dx[3], dx[4], dx[5]) - ref.a_WD_W;
    const Vec3d e_x = x.p_WB - ref.p_WD, e_v = x.v_WB_W - ref.v_WD_W;
    const Vec3d law = -g.kp.cwiseProduct(e_x) - g.kd.cwiseProduct(e_v) - g.ki.cwiseProduct(in.i_x_W_ms);
    // THEN de_v/dt = -kp e_x - kd e_v - ki i_x, exactly (rounding only)
    EXPECT_LT((de_v - law).norm(), 1e-12 * (1.0 + law.norm()));
  }
}

// The attitude loop alone at 1 kHz (ZOH, RK4) to R_WD = I, with the attitude
// integral advanced at the 100 Hz outer rate as the cascade does.
double SettleAttitude(const PidController& law, const Mat3d& R0, double duration) {
  const NominalModel model = PaperModel();
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, Vec3d::Zero(), 9.81));
  boost::numeric::odeint::runge_kutta4<PlantVector> rk4;
  RigidBodyState x;
  x.R_WB = R0;
  PlantVector xv = Pack(x);
  PidIntegralState in;
  const double dt = 1e-3;
  for (int k = 0; k < std::lround(duration / dt); ++k) {
    if (k % 10 == 0) in = law.Integrate(Unpack(xv), FlatReference{}, AttitudeReference{}, 0.01, in);
    PlantInput<double> u;
    u.moment_B_Nm = law.ComputeInner(Unpack(xv), AttitudeReference{}, in).moment_B_Nm;
    rk4.do_step([&](const PlantVector& a, PlantVector& d, double) { plant.Derivatives(a, u, d); }, xv, k * dt, dt);
  }
  return RotationAngle(Unpack(xv).R_WB);
}

TEST(PidInner, ConvergesFromAGridOfStartAttitudesIncludingNearInverted) {
  // GIVEN start attitudes on a grid of axes and angles up to 179 degrees, and
  // the attitude integral on (kI = 40: roots of s^3 + 15 s^2 + 50 s + 40 at -1.0, -3.7, -10.3)
  PidGains g;
  g.kI_R.setConstant(40.0);
  const PidController pid(g, PaperModel());
  const double angles_deg[] = {1, 30, 90, 150, 179};
  const Vec3d axes[] = {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ(), Vec3d(1, 1, 0).normalized(),
                        Vec3d(1, -2, 3).normalized()};
  for (double a : angles_deg) {
    for (const Vec3d& n : axes) {
      // THEN the loop reaches R_WD = I: from 179 degrees e_R ~ sin(theta) first crawls
      // away from the unstable equilibrium at 180 (as for PD); the bounded integral
      // (|kI i_R| <= 5 rad/s^2 against kR e_R <= 50) cannot hold the body there.
      EXPECT_LT(SettleAttitude(pid, ExpSO3<double>(a * M_PI / 180.0 * n), 40.0), 1e-3) << a << " deg";
    }
  }
}


// Hover at 1 m from rest; the controller keeps the nominal 2 kg.
Scenario Hover(const ControllerGains& gains, double duration_s) {
  Scenario s;
  s.vehicle = PaperVehicle();
  HoverStepTrajectory h;
  h.p0_W = h.p1_W = Vec3d(0, 0, 1);
  s.trajectory = Trajectory(h);
  s.initial_state.p_WB = Vec3d(0, 0, 1);
  s.gains = gains;
  s.duration_s = duration_s;
  return s;
}

TEST(PidCascade, RemovesTheSteadyOffsetOfAMassStepThatPdKeeps) {
  // GIVEN hover and +dm at t = 2 s. At rest the thrust m_nom A_z must carry
  // (m + dm) g, so the feedback must supply need = g dm / m_nom.
  const double g = 9.81, m = 2.0;
  const auto with_step = [](Scenario s, double dm) {
    s.disturbances.model_steps = {{ModelStep::Kind::kMass, 2.0, dm, 0.0}};
    return s;
  };
  const PidGains pid;  // kp = 18, ki = 10, |ki i| <= 3 m/s^2
  {
    // +0.5 kg: need = 2.45 m/s^2 < 3. PD: kp e_z = need, e_z = 13.6 cm.
    const double need = g * 0.5 / m;
    const SimulationResult pd = Simulate(with_step(Hover(PdPartOf(pid), 30.0), 0.5));
    EXPECT_NEAR(1.0 - pd.final_state.p_WB.z(), need / 18.0, 0.02 * need / 18.0);
    // THEN PID ends at the reference: its slowest mode (-1.06 +- 0.38j 1/s) leaves
    // e^-30 of a ~0.1 m transient after 28 s; 1e-6 m is RK4 and rounding room.
    const SimulationResult r = Simulate(with_step(Hover(pid, 30.0), 0.5));
    ASSERT_FALSE(r.diverged);
    EXPECT_LT((r.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-6);
  }
  {
    // +1 kg: need = 4.9 m/s^2 beyond the 3 m/s^2 the bounded integral may give:
    // THEN it saturates and kp e_z supplies the rest, e_z = (need - 3) / kp = 10.6 cm
    // (2 %: the residual transient and the drag-free hover make the closed form exact to far better).
    const double need = g * 1.0 / m;
    const SimulationResult r = Simulate(with_step(Hover(pid, 30.0), 1.0));
    ASSERT_FALSE(r.diverged);
    EXPECT_NEAR(1.0 - r.final_state.p_WB.z(), (need - 3.0) / 18.0, 0.02 * (need - 3.0) / 18.0);
  }
}

TEST(PidCascade, AttitudeIntegralRemovesTheAttitudeOffsetOfASteadyTorque) {
  // GIVEN hover with a constant body torque tau = (0.5, -0.3, 0) N m from t = 1 s.
  // At rest (W = W_d = 0) the moment law balances J(-kR e_R - kI i_R) + tau = 0.
  const Vec3d tau(0.5, -0.3, 0.0);
  const auto with_torque = [&](Scenario s) {
    TimeProfile p;
    p.amplitude = tau;
    p.t_start_s = 1.0;
    s.disturbances.torques_B = {p};
    return s;
  };
  SimulationOptions o;
  o.record_log = true;
  PidGains off;
  const SimulationResult r_off = Simulate(with_torque(Hover(off, 30.0)), o);
  ASSERT_FALSE(r_off.diverged);
  // THEN without the attitude integral e_R = J^-1 tau / kR exactly (diagonal J):
  // (0.008, -0.0048, 0); 1e-6 covers the decayed transient.
  const Vec3d expect_off = Vec3d(1.25, 1.25, 2.5).cwiseInverse().cwiseProduct(tau) / 50.0;
  EXPECT_LT((r_off.log.back().e_R_B - expect_off).norm(), 1e-6);
  // and with it e_R vanishes (roots of s^3 + 15 s^2 + 50 s + 40 at -1.0, -3.7, -10.3 1/s).
  PidGains on;
  on.kI_R.setConstant(40.0);
  const SimulationResult r_on = Simulate(with_torque(Hover(on, 30.0)), o);
  ASSERT_FALSE(r_on.diverged);
  EXPECT_LT(r_on.log.back().e_R_B.norm(), 1e-6);
  // Either way the position integral holds the vehicle on the reference.
  EXPECT_LT((r_off.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-5);
  EXPECT_LT((r_on.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-5);
}

TEST(PidCascade, RecoversHoverFromAGridOfStartAttitudesIncludingNearInverted) {
  // GIVEN the full cascade (default PID gains) starting at hover position with the body turned
  // up to 179 degrees; no tilt limit (the start itself is past any)
  const double angles_deg[] = {30, 90, 150, 179};
  const Vec3d axes[] = {Vec3d::UnitX(), Vec3d(1, 1, 0).normalized(), Vec3d(1, -2, 3).normalized()};
  for (double a : angles_deg) {
    for (const Vec3d& n : axes) {
      Scenario s = Hover(PidGains{}, 25.0);
      s.initial_state.R_WB = ExpSO3<double>(a * M_PI / 180.0 * n);
      s.divergence.max_tilt_rad = M_PI;  // cos(tilt) >= -1 always: never trips
      const SimulationResult r = Simulate(s);
      ASSERT_FALSE(r.diverged) << a << " deg: " << r.divergence_reason;
      // THEN it is back on the reference: 1 mm after 25 s (the integral's slowest mode has
      // a 1 s time constant; the fall while inverted is a few metres at most).
      EXPECT_LT((r.final_state.p_WB - Vec3d(0, 0, 1)).norm(), 1e-3) << a << " deg";
      EXPECT_LT(TiltAngle(r.final_state.R_WB), 1e-3) << a << " deg";
    }
  }
}

TEST(PidGainsCheck, RejectsNegativeIntegralGainsAndNonPositiveLimits) {
  PidGains g;
  EXPECT_EQ(ValidatePidGains(g), "");
  g.ki.x() = -1.0;
  EXPECT_NE(ValidatePidGains(g).find("gains.outer.ki"), std::string::npos);
  g = PidGains{};
  g.integral_limit_R_radps2.z() = 0.0;
  EXPECT_NE(ValidatePidGains(g).find("gains.inner.integral_limit_radps2"), std::string::npos);
  Scenario s = Hover(g, 1.0);
  EXPECT_THROW(Simulate(s), std::invalid_argument);
}

}  // namespace
}  // namespace quadsmc
