#include "quadsmc/core/smc_controller.h"

#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <gtest/gtest.h>

#include "quadsmc/core/desired_attitude.h"
#include "quadsmc/core/pd_controller.h"
#include "quadsmc/core/quadrotor_plant.h"
#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

using test::PaperModel;
using test::RandomRotation;
using test::RandomVec;

TEST(SmcInner, AttitudeErrorRateMatchesFiniteDifferences_Eq23) {
  // GIVEN random R_e and e_w, with R_e moving as dR_e/dt = R_e hat(e_w) (eq. 16)
  estimation::Rng rng(31);
  const double eps = 0.7, h = 1e-5;
  for (int i = 0; i < 300; ++i) {
    const Mat3d Re = RandomRotation(rng, 3.0);
    const Vec3d ew = RandomVec(rng, 2.0);
    const auto e_R = [&](double t) { return Vec3d(eps * VeeOfAntisymmetrised(Mat3d(Re * ExpSO3<double>(ew * t)))); };
    const Vec3d fd = (e_R(h) - e_R(-h)) / (2 * h);
    // THEN eq. (23) holds to the central-difference error ~h^2 |e_w|^3 ~ 1e-9.
    EXPECT_LT((fd - AttitudeErrorRate(Re, ew, eps)).norm(), 1e-8);
  }
}

// ds/dt of the inner sliding variable by central differences of the true
// continuous motion: the plant under the moment M held, and R_WD(t) moving
// with w_d, dw_d (its exact motion to second order).
Vec3d InnerSlidingRate(const SmcController& ctrl, const QuadrotorPlant& plant, const RigidBodyState& x,
                       const AttitudeReference& ref, const Vec3d& M, double h) {
  PlantInput<double> u;
  u.moment_B_Nm = M;
  const auto s_at = [&](double t) {
    // Plant state at t by one RK4 step (exact to O(h^5)).
    boost::numeric::odeint::runge_kutta4<PlantVector> rk4;
    PlantVector xv = Pack(x);
    rk4.do_step([&](const PlantVector& a, PlantVector& d, double) { plant.Derivatives(a, u, d); }, xv, 0.0, t);
    AttitudeReference r = ref;
    r.R_WD = ref.R_WD * ExpSO3<double>(ref.w_WD_D * t + 0.5 * ref.dw_WD_D * t * t);
    r.w_WD_D = ref.w_WD_D + ref.dw_WD_D * t;
    return ctrl.ComputeInner(Unpack(xv), r).smc_s_B_radps;
  };
  return (s_at(h) - s_at(-h)) / (2 * h);
}

TEST(SmcInner, MomentLawEnforcesTheReachingLawAtRandomStates_Eq22_ErratumE2) {
  // GIVEN random attitudes, rates and references, and the corrected eq. (25)
  estimation::Rng rng(32);
  SmcGains g;
  g.inner.beta = Vec3d(10, 8, 12);
  g.inner.lambda = Vec3d(5, 4, 6);
  g.inner.gamma = Vec3d(0.5, 0.3, 0.7);
  g.inner.phi = Vec3d::Constant(0.2);
  g.inner.epsilon = 0.5;
  const NominalModel model{2.0, (Mat3d() << 0.03, 0.001, 0, 0.001, 0.04, 0.002, 0, 0.002, 0.06).finished(),
                           Vec3d::Zero(), 9.81};
  const SmcController ctrl(g, model);
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, Vec3d::Zero(), 9.81));
  int compared = 0;
  for (int i = 0; i < 300; ++i) {
    RigidBodyState x;
    x.R_WB = RandomRotation(rng, 3.0);
    x.w_WB_B = RandomVec(rng, 3.0);
    AttitudeReference ref;
    ref.R_WD = RandomRotation(rng, 3.0);
    ref.w_WD_D = RandomVec(rng, 2.0);
    ref.dw_WD_D = RandomVec(rng, 2.0);
    const InnerLoopOutput out = ctrl.ComputeInner(x, ref);
    const Vec3d ds = InnerSlidingRate(ctrl, plant, x, ref, out.moment_B_Nm, 1e-4);
    const Vec3d reach = -g.inner.lambda.cwiseProduct(out.smc_s_B_radps) -
                        g.inner.gamma.cwiseProduct(Sat(out.smc_s_B_radps.cwiseQuotient(g.inner.phi)));
    // THEN ds/dt = -lambda s - gamma sat(s/phi): central differences at h = 1e-4
    // have error ~h^2 |d3s| ~ 1e-6 for these O(1)-O(10) signals.
    EXPECT_LT((ds - reach).norm(), 1e-5 * (1.0 + reach.norm())) << "state " << i;
    ++compared;
  }
  EXPECT_EQ(compared, 300);
}

TEST(SmcInner, PrintedEq25DoesNotEnforceTheReachingLaw_ErratumE2) {
  // The printed bracket J(-beta de_R + w x Jw - J hat(e_w) R_e^T w_d + J R_e^T dw_d + J(-lambda s - gamma sgn))
  // mixes units; on the Table 1 inertia its ds/dt misses the reaching law by orders of magnitude.
  estimation::Rng rng(33);
  SmcGains g;
  g.inner.phi = Vec3d::Constant(1e-9);  // sat(s/phi) = sgn(s), as printed
  const NominalModel model = PaperModel();
  const SmcController ctrl(g, model);
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, Vec3d::Zero(), 9.81));
  const Mat3d& J = model.inertia_B_kgm2;
  double worst_ratio = 0.0;
  for (int i = 0; i < 50; ++i) {
    RigidBodyState x;
    x.R_WB = RandomRotation(rng, 2.0);
    x.w_WB_B = RandomVec(rng, 2.0);
    AttitudeReference ref;
    ref.R_WD = RandomRotation(rng, 2.0);
    ref.w_WD_D = RandomVec(rng, 1.0);
    ref.dw_WD_D = RandomVec(rng, 1.0);
    const InnerLoopOutput out = ctrl.ComputeInner(x, ref);
    const Mat3d Re = ref.R_WD.transpose() * x.R_WB;
    const Vec3d de_R = AttitudeErrorRate(Re, out.e_w, g.inner.epsilon);
    const Vec3d sgn = out.smc_s_B_radps.unaryExpr([](double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); });
    const Vec3d printed = J * (-g.inner.beta.cwiseProduct(de_R) + x.w_WB_B.cross(J * x.w_WB_B) -
                               J * Hat(out.e_w) * Re.transpose() * ref.w_WD_D + J * Re.transpose() * ref.dw_WD_D +
                               J * (-g.inner.lambda.cwiseProduct(out.smc_s_B_radps) - g.inner.gamma.cwiseProduct(sgn)));
    const Vec3d ds = InnerSlidingRate(ctrl, plant, x, ref, printed, 1e-4);
    const Vec3d reach = -g.inner.lambda.cwiseProduct(out.smc_s_B_radps) - g.inner.gamma.cwiseProduct(sgn);
    worst_ratio = std::max(worst_ratio, (ds - reach).norm() / reach.norm());
  }
  EXPECT_GT(worst_ratio, 1.0);  // wrong by more than the reaching law itself
}

TEST(SmcOuter, ThrustLawEnforcesTheReachingLawWhenAttitudeIsTracked_Eq8) {
  // GIVEN random positions, velocities and references, with the body at R_WD
  // (the inner loop's job) so the full F_d is delivered.
  estimation::Rng rng(34);
  SmcGains g;
  g.outer.c = Vec3d(1.3, 1.5, 2.0);
  g.outer.k = Vec3d(1.2, 1.0, 2.2);
  g.outer.eta = Vec3d(3.0, 2.0, 5.0);
  g.outer.phi = Vec3d(0.5, 0.4, 0.3);
  const NominalModel model = PaperModel();
  const SmcController ctrl(g, model);
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, model.drag_Ns_per_m, 9.81));
  for (int i = 0; i < 300; ++i) {
    RigidBodyState x;
    x.p_WB = RandomVec(rng, 3.0);
    x.v_WB_W = RandomVec(rng, 2.0);
    FlatReference ref;
    ref.p_WD = RandomVec(rng, 3.0);
    ref.v_WD_W = RandomVec(rng, 2.0);
    ref.a_WD_W = RandomVec(rng, 2.0);
    ref.yaw_rad = 0.3 * i;
    const OuterLoopOutput out = ctrl.ComputeOuter(x, ref);
    x.R_WB = out.attitude.R_WD;
    PlantInput<double> u;
    u.thrust_N = ThrustAlongBodyZ(out.force_W_N, x.R_WB);
    PlantVector dx{};
    plant.Derivatives(Pack(x), u, dx);
    const Vec3d a(dx[3], dx[4], dx[5]);
    // ds/dt = c e_v + a_d - a, exactly (eqs. 7, 9) for a reference with this a_d.
    const Vec3d ds = g.outer.c.cwiseProduct(ref.v_WD_W - x.v_WB_W) + ref.a_WD_W - a;
    const Vec3d reach = -g.outer.k.cwiseProduct(out.smc_s_W_mps) -
                        g.outer.eta.cwiseProduct(Sat(out.smc_s_W_mps.cwiseQuotient(g.outer.phi)));
    EXPECT_LT((ds - reach).norm(), 1e-12 * (1.0 + reach.norm()));
    EXPECT_GT(u.thrust_N, 0.0);
  }
}

// Integrates the attitude loop alone (inner law at 1 kHz, ZOH, RK4) to a fixed
// R_WD = I and returns the final attitude error angle.
template <class Law>
double SettleAttitude(const Law& law, const Mat3d& R0, double duration) {
  const NominalModel model = PaperModel();
  const QuadrotorPlant plant(MakePlantParams(model.mass_kg, model.inertia_B_kgm2, Vec3d::Zero(), 9.81));
  boost::numeric::odeint::runge_kutta4<PlantVector> rk4;
  RigidBodyState x;
  x.R_WB = R0;
  PlantVector xv = Pack(x);
  const double dt = 1e-3;
  for (int k = 0; k < std::lround(duration / dt); ++k) {
    PlantInput<double> u;
    u.moment_B_Nm = law.ComputeInner(Unpack(xv), AttitudeReference{}).moment_B_Nm;
    rk4.do_step([&](const PlantVector& a, PlantVector& d, double) { plant.Derivatives(a, u, d); }, xv, k * dt, dt);
  }
  return RotationAngle(Unpack(xv).R_WB);
}

TEST(AttitudeLoops, ConvergeFromAGridOfStartAttitudesIncludingNearInverted) {
  // GIVEN start attitudes on a grid of axes and angles up to 179 degrees
  const SmcController smc(SmcGains{}, PaperModel());
  const PdController pd(PdGains{}, PaperModel());
  const double angles_deg[] = {1, 30, 90, 150, 179};
  const Vec3d axes[] = {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ(), Vec3d(1, 1, 0).normalized(),
                        Vec3d(1, -2, 3).normalized()};
  for (double a : angles_deg) {
    for (const Vec3d& n : axes) {
      const Mat3d R0 = ExpSO3<double>(a * M_PI / 180.0 * n);
      // THEN both attitude loops reach R_WD = I. e_R = eps (R_e - R_e^T)^vee
      // ~ sin(theta) vanishes at 180 degrees (an unstable equilibrium of every
      // geometric law), so a start at 179 degrees first crawls away from it:
      // 40 s is enough for 1 mrad from there with Table 2 Case 2 gains.
      EXPECT_LT(SettleAttitude(smc, R0, 40.0), 1e-3) << "SMC from " << a << " deg";
      EXPECT_LT(SettleAttitude(pd, R0, 40.0), 1e-3) << "PD from " << a << " deg";
    }
  }
}

}  // namespace
}  // namespace quadsmc
