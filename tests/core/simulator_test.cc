#include "quadsmc/core/simulator.h"

#include <gtest/gtest.h>

#include "tests/common/random_states.h"

namespace quadsmc {
namespace {

using test::PaperVehicle;

Scenario Helix() {
  Scenario s;
  s.vehicle = PaperVehicle();
  s.trajectory = PaperHelix();
  return s;
}

TEST(Simulator, HelixTracksWithinOneOuterSampleOfMotionAfterTheTransient) {
  // GIVEN the paper's helix with the default (Table-4-fit) SMC gains
  const SimulationResult r = Simulate(Helix());
  ASSERT_FALSE(r.diverged);
  // THEN in the second half the RMS error per axis is below the distance the
  // reference moves in one 10 ms outer-loop period (|v_d| = 1.02 m/s -> 1 cm):
  // a sampled loop that tracks cannot be held to less than its own sampling.
  for (int i = 0; i < 3; ++i) EXPECT_LT(r.metrics.position[i].rms_last_half, 0.0102) << "axis " << i;
  // and the initial 1 m offset in x (p_d(0) = (1, 0, 1)) is the maximum error (Table 4: MAE_x = 1).
  EXPECT_NEAR(r.metrics.position[0].mae, 1.0, 1e-12);
}

TEST(Simulator, HelixCase1LandsNearTable4WithTheErrataOuterGains) {
  // GIVEN Case 1 (+0.5 kg at 8 s, +10 % inertia at 16 s) and the outer gains
  // of docs/errata.md (c = 1.35, k = 1.29, eta = 4.79, phi = 0.1), inner Table 2 Case 2
  Scenario s = Helix();
  s.disturbances.model_steps = {{ModelStep::Kind::kMass, 8.0, 0.5, 0.0}, {ModelStep::Kind::kInertia, 16.0, 0.0, 0.1}};
  const SimulationResult r = Simulate(s);
  ASSERT_FALSE(r.diverged);
  // THEN IAE_x, ISE_x and MAE_y are within 15 % of Table 4's SMC + SMC row
  // (the paper does not give its outer gains, so 15 % is the agreement we require).
  EXPECT_NEAR(r.metrics.position[0].iae, 1.0367, 0.15 * 1.0367);
  EXPECT_NEAR(r.metrics.position[0].ise, 0.6080, 0.15 * 0.6080);
  EXPECT_NEAR(r.metrics.position[1].mae, 0.2608, 0.15 * 0.2608);
}

// Hover at 1 m, +0.5 kg at t = 2 s, controller keeps the nominal 2 kg.
Scenario HoverWithMassStep(const ControllerGains& gains) {
  Scenario s;
  s.vehicle = PaperVehicle();
  HoverStepTrajectory h;
  h.p0_W = h.p1_W = Vec3d(0, 0, 1);
  s.trajectory = Trajectory(h);
  s.initial_state.p_WB = Vec3d(0, 0, 1);
  s.gains = gains;
  s.duration_s = 30.0;
  s.disturbances.model_steps = {{ModelStep::Kind::kMass, 2.0, 0.5, 0.0}};
  return s;
}

TEST(Simulator, MassStepOffsetsMatchTheSteadyStateOfEachLaw) {
  // At rest the thrust m_nom A_z must carry (m + dm) g: the loop needs
  // A_z - g = g dm / m_nom = 2.4525 m/s^2 from its feedback terms.
  const double need = 9.81 * 0.5 / 2.0;
  SmcGains smc;  // c = 1.35, k = 1.29, eta = 4.79, phi = 0.1
  {
    // SMC, eta > need: inside the boundary layer (k + eta/phi) s = need, e_z = s / c = 3.69 cm.
    const SimulationResult r = Simulate(HoverWithMassStep(smc));
    const double s = need / (1.29 + 4.79 / 0.1);
    EXPECT_NEAR(1.0 - r.final_state.p_WB.z(), s / 1.35, 0.02 * s / 1.35);
  }
  {
    // SMC, eta = 0.5 < need (docs/errata.md): outside the layer k s + eta = need, e_z = 1.12 m.
    SmcGains weak = smc;
    weak.outer.eta.setConstant(0.5);
    const SimulationResult r = Simulate(HoverWithMassStep(weak));
    EXPECT_NEAR(1.0 - r.final_state.p_WB.z(), (need - 0.5) / 1.29 / 1.35, 0.02);
  }
  {
    // PD + PD has no integral action: kp e_z = need, e_z = 13.6 cm.
    const SimulationResult r = Simulate(HoverWithMassStep(PdGains{}));
    EXPECT_NEAR(1.0 - r.final_state.p_WB.z(), need / 18.0, 0.02 * need / 18.0);
  }
}

TEST(Simulator, SameInputsGiveBitIdenticalResults) {
  Scenario s = Helix();
  s.disturbances.gusts_W = {GustSpec{Vec3d(0.5, 0.5, 0.2), 0.5, 0.0, 1e9, 42}};
  const SimulationResult a = Simulate(s), b = Simulate(s);
  EXPECT_EQ(a.metrics.position[0].iae, b.metrics.position[0].iae);
  EXPECT_EQ(a.metrics.inputs[3].isci, b.metrics.inputs[3].isci);
  EXPECT_EQ(a.final_state.p_WB, b.final_state.p_WB);
  // A different gust seed is a different run.
  s.disturbances.gusts_W[0].seed = 43;
  EXPECT_NE(Simulate(s).final_state.p_WB, a.final_state.p_WB);
}

TEST(Simulator, ADivergingRunEndsEarlyWithoutThrowing) {
  // GIVEN gains that destabilise the cascade (an outer loop far faster than the inner one)
  Scenario s = Helix();
  SmcGains g;
  g.outer.k.setConstant(200.0);
  g.outer.c.setConstant(50.0);
  g.inner.beta.setConstant(0.5);
  g.inner.lambda.setConstant(0.2);
  s.gains = g;
  SimulationResult r;
  ASSERT_NO_THROW(r = Simulate(s));
  EXPECT_TRUE(r.diverged);
  EXPECT_LT(r.diverged_at_s, s.duration_s);
  EXPECT_FALSE(r.divergence_reason.empty());
  EXPECT_LT(r.metrics.duration_s, s.duration_s);
}

TEST(Simulator, RotationStaysOnSO3AndDriftsWithoutReprojection) {
  const Scenario s = Helix();
  SimulationOptions on, off;
  off.reorthonormalise = false;
  const auto drift = [](const SimulationResult& r) {
    return (r.final_state.R_WB.transpose() * r.final_state.R_WB - Mat3d::Identity()).norm();
  };
  const double with = drift(Simulate(s, on)), without = drift(Simulate(s, off));
  // One Newton polar step per outer period keeps it at round-off (~1e-15);
  // without it RK4's O(h^5) per-step error accumulates over 20,000 steps.
  EXPECT_LT(with, 1e-13);
  EXPECT_GT(without, 10.0 * with);
}

TEST(Simulator, Rk4AtOneKilohertzAgreesWithTightDormandPrince) {
  Scenario s = Helix();
  s.duration_s = 5.0;
  const SimulationResult rk4 = Simulate(s);
  s.integrator = IntegratorKind::kDopri5;
  const SimulationResult dp = Simulate(s);
  // docs/errata.md: RK4 at 1 kHz is converged (substeps change errors by < 1e-10);
  // adaptive Dormand-Prince at 1e-10 tolerances agrees to ~1e-8 m here.
  EXPECT_LT((rk4.final_state.p_WB - dp.final_state.p_WB).norm(), 1e-7);
  EXPECT_NEAR(rk4.metrics.position[0].iae, dp.metrics.position[0].iae, 1e-7);
}

TEST(Simulator, InnerReachingLawHoldsAlongAClosedLoopRun) {
  // GIVEN the helix on the Table 1 vehicle (motors unsaturated: no limits; the
  // controller's nominal model is the plant), logged at the 1 kHz control rate
  Scenario s = Helix();
  s.duration_s = 6.0;
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 1000.0;
  const SimulationResult r = Simulate(s, o);
  ASSERT_EQ(r.log.size(), 6000u);
  const SmcInnerGains g = std::get<SmcGains>(s.gains).inner;
  const Mat3d J_inv = s.vehicle.inertia_B_kgm2.inverse();
  const double dt = 1e-3;
  int checked = 0;
  for (std::size_t k = 1000; k + 1 < r.log.size(); ++k) {
    // Skip the steps that straddle an outer update (every 10th): the held w_d, dw_d jump there.
    if ((k + 1) % 10 == 0) continue;
    const LogRow& a = r.log[k];
    const LogRow& b = r.log[k + 1];
    const auto reach = [&](const Vec3d& sv) {
      return Vec3d(-g.lambda.cwiseProduct(sv) - g.gamma.cwiseProduct(Sat(sv.cwiseQuotient(g.phi))));
    };
    const Vec3d ds_fd = (b.smc_s_inner_radps - a.smc_s_inner_radps) / dt;
    const Vec3d reach_mid = 0.5 * (reach(a.smc_s_inner_radps) + reach(b.smc_s_inner_radps));
    // THEN ds/dt follows -lambda s - gamma sat(s/phi). The law holds exactly at
    // each sample; within a step the moment is held (ZOH) while the law's moment
    // moves to the next sample's value, so ds/dt can drift from the reaching law
    // by up to J^-1 |M_{k+1} - M_k| over the step, about half of it on average.
    const Vec3d dM = b.u.tail<3>() - a.u.tail<3>();
    const double bound = (J_inv * dM).norm() + 1e-6;
    EXPECT_LE((ds_fd - reach_mid).norm(), bound) << "t = " << a.t_s;
    ++checked;
  }
  EXPECT_GT(checked, 4000);
}

TEST(Simulator, MotorLimitsAreRealAndCounted) {
  // GIVEN a 2:1 thrust-to-weight vehicle asked for a 3 m step in 0 s
  Scenario s;
  s.vehicle = PaperVehicle();
  s.vehicle.inertia_B_kgm2 = Vec3d(0.035, 0.035, 0.06).asDiagonal();
  s.vehicle.motor_limits_enabled = true;
  s.vehicle.motor_thrust_min_N = 0.3;
  s.vehicle.motor_thrust_max_N = 9.8;
  HoverStepTrajectory h;
  h.p0_W = Vec3d(0, 0, 1);
  h.p1_W = Vec3d(3, 0, 4);
  h.t_step_s = 0.5;
  s.trajectory = Trajectory(h);
  s.initial_state.p_WB = Vec3d(0, 0, 1);
  s.duration_s = 8.0;
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 1000.0;
  const SimulationResult r = Simulate(s, o);
  EXPECT_GT(r.metrics.motor_saturation_share, 0.0);
  for (const LogRow& row : r.log) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(row.motor_thrusts_N[i], 0.3 - 1e-12);
      EXPECT_LE(row.motor_thrusts_N[i], 9.8 + 1e-12);
    }
    EXPECT_LE(row.u[0], 4 * 9.8 + 1e-9);  // total thrust bounded by four motors
  }
}

TEST(Simulator, RejectsTheImproperEq35UnlessAllowed) {
  Scenario s;
  s.vehicle = PaperVehicle();
  s.trajectory = PaperAttitudeReference(true);
  s.duration_s = 2.0;
  EXPECT_NE(ValidateScenario(s).find("not a rotation"), std::string::npos);
  EXPECT_THROW(Simulate(s), std::invalid_argument);
  s.allow_improper_reference = true;
  EXPECT_NO_THROW(Simulate(s));
}

// GIVEN estimation specs with one field out of range each
// THEN the message names it by its scenario-file key, unit suffix included: the part
//   before ':' is the dotted path the scenario reader reports the error at.
TEST(ValidateEstimation, NamesEachFieldByItsScenarioKey) {
  ASSERT_EQ(ValidateEstimation(EstimationSpec{}), "");
  EstimationSpec kf;
  kf.range_kf.measurement_variance_m2 = 0.0;
  EXPECT_EQ(ValidateEstimation(kf), "estimation.range_kf: process_variance_m2 >= 0, measurement_variance_m2 > 0");
  EstimationSpec nlos;
  nlos.uwb.nlos_scale_m = -1.0;
  EXPECT_EQ(ValidateEstimation(nlos), "estimation.sensors.uwb: nlos_shape > 0, nlos_scale_m >= 0");
  EstimationSpec prior;
  prior.log_anchor_prior_sigma_m = -0.1;  // read from estimation.flight_log.anchor_prior_sigma_m
  EXPECT_EQ(ValidateEstimation(prior), "estimation.flight_log.anchor_prior_sigma_m: must be >= 0");
}

TEST(Simulator, FeedforwardOnlyRatesLetStiffOuterGainsOscillate) {
  // Why numerical differentiation is the default (docs/controllers.md): with
  // eta/phi = 48 the position loop asks R_WD to move faster than the inner loop
  // follows unless w_d carries that motion.
  Scenario s = Helix();
  s.rate_source = AttitudeRateSource::kFeedforward;
  const SimulationResult ff = Simulate(s);
  s.rate_source = AttitudeRateSource::kNumerical;
  const SimulationResult num = Simulate(s);
  EXPECT_GT(ff.metrics.position[0].rms_last_half, 100.0 * num.metrics.position[0].rms_last_half);
}

}  // namespace
}  // namespace quadsmc
