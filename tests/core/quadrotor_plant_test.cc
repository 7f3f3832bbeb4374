#include "quadsmc/core/quadrotor_plant.h"

#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>

#include "quadsmc/core/plant_algebra.h"
#include <gtest/gtest.h>

#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

namespace odeint = boost::numeric::odeint;

PlantVector Integrate(const QuadrotorPlant& plant, PlantVector x, const PlantInput<double>& u, double duration,
                      double dt) {
  odeint::runge_kutta4<PlantVector> rk4;
  const auto sys = [&](const PlantVector& xs, PlantVector& dx, double) { plant.Derivatives(xs, u, dx); };
  const long n = std::lround(duration / dt);
  for (long k = 0; k < n; ++k) rk4.do_step(sys, x, k * dt, dt);
  return x;
}

TEST(QuadrotorPlant, HoverIsAnExactEquilibrium) {
  // GIVEN level attitude, zero velocity, thrust m g, no moment
  const QuadrotorPlant plant(MakePlantParams(2.0, Vec3d(1.25, 1.25, 2.5).asDiagonal(), Vec3d::Constant(0.012), 9.81));
  RigidBodyState s;
  s.p_WB = Vec3d(1, 2, 3);
  s.R_WB = RotZ(0.7);  // any yaw
  PlantInput<double> u;
  u.thrust_N = 2.0 * 9.81;
  PlantVector dx{};
  plant.Derivatives(Pack(s), u, dx);
  // THEN every derivative is zero (to the rounding of m g / m - g)
  for (double d : dx) EXPECT_NEAR(d, 0.0, 1e-15);
}

TEST(QuadrotorPlant, TorqueFreeBodyConservesAngularMomentumAndEnergy) {
  // GIVEN an asymmetric body spinning about a generic axis, no moment, no thrust
  const Mat3d J = Vec3d(0.03, 0.05, 0.07).asDiagonal();
  const QuadrotorPlant plant(MakePlantParams(1.0, J, Vec3d::Zero(), 9.81));
  RigidBodyState s;
  s.w_WB_B = Vec3d(1.0, 3.0, -2.0);
  const Vec3d L0_W = s.R_WB * J * s.w_WB_B;
  const double E0 = 0.5 * s.w_WB_B.dot(J * s.w_WB_B);
  // WHEN integrated for 10 s with RK4 at 1 kHz
  const RigidBodyState end = Unpack(Integrate(plant, Pack(s), PlantInput<double>{}, 10.0, 1e-3));
  // THEN momentum in W and kinetic energy are kept: RK4's global error is
  // O((w dt)^4) ~ (3.7e-3)^4 ~ 2e-10 per unit time; allow 1e-8 relative over 10 s.
  const Vec3d L_W = end.R_WB * J * end.w_WB_B;
  EXPECT_LT((L_W - L0_W).norm() / L0_W.norm(), 1e-8);
  EXPECT_NEAR(0.5 * end.w_WB_B.dot(J * end.w_WB_B), E0, 1e-8 * E0);
  // and R drifts off SO(3) only by round-off-level amounts without re-projection
  EXPECT_LT((end.R_WB.transpose() * end.R_WB - Mat3d::Identity()).norm(), 1e-9);
}

TEST(QuadrotorPlant, DragOnlyDecayMatchesTheAnalyticSolution) {
  // GIVEN level hover thrust and an initial horizontal velocity: m dv/dt = -K v
  const double m = 2.0, k = 0.3;
  const QuadrotorPlant plant(MakePlantParams(m, Mat3d::Identity(), Vec3d(k, k, k), 9.81));
  RigidBodyState s;
  s.v_WB_W = Vec3d(2.0, -1.0, 0.0);
  PlantInput<double> u;
  u.thrust_N = m * 9.81;
  const double T = 5.0;
  const RigidBodyState end = Unpack(Integrate(plant, Pack(s), u, T, 1e-3));
  // THEN v(T) = v0 exp(-k T / m), x(T) = v0 m / k (1 - exp(-k T / m)); RK4 error ~1e-15 here.
  const double decay = std::exp(-k * T / m);
  EXPECT_NEAR(end.v_WB_W.x(), 2.0 * decay, 1e-12);
  EXPECT_NEAR(end.v_WB_W.y(), -1.0 * decay, 1e-12);
  EXPECT_NEAR(end.p_WB.x(), 2.0 * m / k * (1.0 - decay), 1e-11);
  EXPECT_NEAR(end.p_WB.z(), 0.0, 1e-12);
}

TEST(QuadrotorPlant, RotationMatchesAnIndependentQuaternionIntegration) {
  // GIVEN a constant body rate (a spinning symmetric body keeps it: J = I)
  const QuadrotorPlant plant(MakePlantParams(1.0, Mat3d::Identity(), Vec3d::Zero(), 9.81));
  RigidBodyState s;
  s.w_WB_B = Vec3d(0.4, -1.1, 2.3);
  const double T = 3.0;
  const RigidBodyState end = Unpack(Integrate(plant, Pack(s), PlantInput<double>{}, T, 1e-3));
  // THEN R(T) = exp(hat(w) T), the closed form of q' = q (0, w)/2 with constant w.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(s.w_WB_B.norm() * T, s.w_WB_B.normalized()));
  EXPECT_LT((end.R_WB - q.toRotationMatrix()).norm(), 1e-10);
}

TEST(QuadrotorPlant, DerivativesAcceptFloat) {
  // The plant is templated on the scalar so float32 firmware models can run it.
  const QuadrotorPlant plant(MakePlantParams(2.0, Mat3d::Identity(), Vec3d::Zero(), 9.81));
  std::array<float, 18> x{};
  x[6] = x[10] = x[14] = 1.0f;
  PlantInput<float> u;
  u.thrust_N = 2.0f * 9.81f;
  std::array<float, 18> dx{};
  plant.Derivatives(x, u, dx);
  EXPECT_NEAR(dx[5], 0.0f, 1e-6f);  // float rounding of 9.81
}

// The simulator's specialised derivative and odeint stepping through the
// fixed-size algebra claim bit-identity with the generic path (each skipped
// term is an exact zero); compared with ==, no tolerance.
RigidBodyState RandomState(estimation::Rng& rng) {
  RigidBodyState s;
  s.p_WB = test::UniformVec3(rng, -3.0, 3.0);
  s.v_WB_W = test::UniformVec3(rng, -3.0, 3.0);
  s.R_WB = ExpSO3<double>(test::UniformVec3(rng, -3.0, 3.0));
  s.w_WB_B = test::UniformVec3(rng, -3.0, 3.0);
  return s;
}

PlantInput<double> RandomInput(estimation::Rng& rng, bool external) {
  PlantInput<double> u;
  u.thrust_N = 20.0 + test::UniformIn(rng, -2.0, 2.0);
  u.moment_B_Nm = test::UniformVec3(rng, -2.0, 2.0);
  if (external) {
    u.force_ext_W_N = test::UniformVec3(rng, -2.0, 2.0);
    u.torque_ext_B_Nm = test::UniformVec3(rng, -2.0, 2.0);
  }
  return u;
}

TEST(QuadrotorPlant, SpecialisedDerivativeIsBitIdenticalToTheGenericOne) {
  estimation::Rng rng(11);
  Mat3d J_full;
  J_full << 0.02, 0.001, -0.0005, 0.001, 0.025, 0.0002, -0.0005, 0.0002, 0.04;
  const QuadrotorPlant diagonal(MakePlantParams(1.7, Vec3d(0.02, 0.021, 0.04).asDiagonal(), Vec3d(0.1, 0.2, 0.3), 9.8));
  const QuadrotorPlant full(MakePlantParams(1.7, J_full, Vec3d(0.1, 0.2, 0.3), 9.8));
  ASSERT_TRUE(diagonal.diagonal_inertia());
  ASSERT_FALSE(full.diagonal_inertia());
  for (int trial = 0; trial < 200; ++trial) {
    const PlantVector x = Pack(RandomState(rng));
    for (const bool external : {false, true}) {
      const PlantInput<double> u = RandomInput(rng, external);
      PlantVector generic{}, fast{};
      diagonal.Derivatives(x, u, generic);
      if (external) {
        diagonal.DerivativesFast<true, true>(x, u, fast);
      } else {
        diagonal.DerivativesFast<true, false>(x, u, fast);
      }
      EXPECT_EQ(generic, fast) << "diagonal J, external " << external;
      full.Derivatives(x, u, generic);
      if (external) {
        full.DerivativesFast<false, true>(x, u, fast);
      } else {
        full.DerivativesFast<false, false>(x, u, fast);
      }
      EXPECT_EQ(generic, fast) << "full J, external " << external;
    }
  }
}

// GIVEN a plant with an anisotropic rotor drag D (body frame) and random states
// WHEN its derivative is compared with the same plant without D
// THEN the difference is -R_WB D R_WB^T v_WB_W / m computed by Eigen (to 1e-14:
//   a few ulp of the O(10) terms), it only touches dv/dt, it never adds energy
//   (v . F <= 0 for D >= 0), and the specialised derivative stays bit-identical.
TEST(QuadrotorPlant, RotorDragIsTheBodyFrameForceOfItsEquation) {
  estimation::Rng rng(21);
  const double m = 1.3;
  const Vec3d D(0.45, 0.3, 0.06);
  const Mat3d J = Vec3d(0.02, 0.021, 0.04).asDiagonal();
  const QuadrotorPlant with(MakePlantParams(m, J, Vec3d(0.1, 0.2, 0.3), 9.8, D));
  const QuadrotorPlant without(MakePlantParams(m, J, Vec3d(0.1, 0.2, 0.3), 9.8));
  constexpr double kTol = 1e-14;
  for (int trial = 0; trial < 200; ++trial) {
    const RigidBodyState s = RandomState(rng);
    const PlantVector x = Pack(s);
    const PlantInput<double> u = RandomInput(rng, trial % 2 == 0);
    PlantVector a{}, b{}, fast{};
    with.Derivatives(x, u, a);
    without.Derivatives(x, u, b);
    const Vec3d expected = -s.R_WB * D.asDiagonal() * s.R_WB.transpose() * s.v_WB_W / m;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[3 + i] - b[3 + i], expected[i], kTol) << "trial " << trial;
    for (int i : {0, 1, 2, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17}) EXPECT_EQ(a[i], b[i]);
    EXPECT_LE(s.v_WB_W.dot(expected), 0.0);
    if (trial % 2 == 0) {
      with.DerivativesFast<true, true>(x, u, fast);
    } else {
      with.DerivativesFast<true, false>(x, u, fast);
    }
    EXPECT_EQ(a, fast);
  }
}

// GIVEN an isotropic rotor drag D = k I
// WHEN it is compared with the world-frame drag K = k I of eq. (3)
// THEN both give the same acceleration whatever the attitude (R k I R^T = k I):
//   the paper's isotropic drag is the isotropic case of the rotor drag.
TEST(QuadrotorPlant, IsotropicRotorDragEqualsTheWorldFrameDrag) {
  estimation::Rng rng(22);
  const double k = 0.3;
  const Mat3d J = Vec3d(0.02, 0.021, 0.04).asDiagonal();
  const QuadrotorPlant body(MakePlantParams(1.3, J, Vec3d::Zero(), 9.8, Vec3d::Constant(k)));
  const QuadrotorPlant world(MakePlantParams(1.3, J, Vec3d::Constant(k), 9.8));
  for (int trial = 0; trial < 100; ++trial) {
    const PlantVector x = Pack(RandomState(rng));
    const PlantInput<double> u = RandomInput(rng, false);
    PlantVector a{}, b{};
    body.Derivatives(x, u, a);
    world.Derivatives(x, u, b);
    // 1e-14: R R^T = I to ~1e-16 per entry, times |v| <= 5 m/s and k / m.
    for (int i = 0; i < 18; ++i) EXPECT_NEAR(a[i], b[i], 1e-14) << "entry " << i;
  }
}

TEST(QuadrotorPlant, FixedArrayAlgebraStepsBitIdenticallyToOdeintsDefault) {
  estimation::Rng rng(12);
  const QuadrotorPlant plant(MakePlantParams(1.7, Vec3d(0.02, 0.021, 0.04).asDiagonal(), Vec3d(0.1, 0.2, 0.3), 9.8));
  odeint::runge_kutta4<PlantVector> reference;
  odeint::runge_kutta4<PlantVector, double, PlantVector, double, FixedArrayAlgebra, SkipZeroOperations> fast;
  PlantVector a = Pack(RandomState(rng));
  PlantVector b = a;
  const PlantInput<double> u = RandomInput(rng, true);
  const auto sys = [&](const PlantVector& xs, PlantVector& dx, double) { plant.Derivatives(xs, u, dx); };
  for (int k = 0; k < 1000; ++k) {
    reference.do_step(sys, a, k * 1e-3, 1e-3);
    fast.do_step(sys, b, k * 1e-3, 1e-3);
  }
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace quadsmc
