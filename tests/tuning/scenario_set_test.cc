#include "quadsmc/tuning/scenario_set.h"

#include <set>

#include <gtest/gtest.h>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/scenario_writer.h"
#include "quadsmc/io/yaml_reader.h"
#include "tests/common/simulation_equality.h"
#include "tests/common/trajectory_case.h"
#include "quadsmc/tuning/tuning_config.h"

namespace quadsmc::tuning {
namespace {

using test_support::Case;

ScenarioSetSpec Spec(int samples) {
  ScenarioSetSpec s;
  s.vehicle.mass_kg = 2.0;
  s.vehicle.motor_limits_enabled = true;
  s.vehicle.motor_thrust_max_N = 10.0;
  s.trajectories = {Case("helix", PaperHelix(), 20.0), Case("circle", PaperVerticalCircle(), 10.0)};
  DisturbanceCase payload{"payload", {}};
  payload.disturbances.model_steps.push_back({ModelStep::Kind::kMass, 8.0, 0.5, 0.0});
  s.cases = {{"nominal", {}}, payload};
  s.monte_carlo = {samples, true, 77, 10.0, 20.0, 30.0, 5.0};
  return s;
}

TEST(ScenarioSet, CrossProductInFixedOrderWithNamedRuns) {
  const std::vector<Scenario> set = BuildScenarioSet(Spec(2));
  ASSERT_EQ(set.size(), 2u * 2u * 3u);  // trajectories x cases x (nominal + 2 samples)
  EXPECT_EQ(set[0].name, "helix/nominal");
  EXPECT_EQ(set[1].name, "helix/nominal/mc0");
  EXPECT_EQ(set[5].name, "helix/payload/mc1");
  EXPECT_EQ(set[6].name, "circle/nominal");
  EXPECT_EQ(set[6].duration_s, 10.0);
  EXPECT_TRUE(set[0].disturbances.model_steps.empty());
  EXPECT_EQ(set[3].disturbances.model_steps.size(), 1u);  // the payload step only
}

TEST(ScenarioSet, SamplesAreSeededWithinBoundsAndSharedAcrossTrajectories) {
  const std::vector<Scenario> a = BuildScenarioSet(Spec(8));
  const std::vector<Scenario> b = BuildScenarioSet(Spec(8));
  const std::size_t per_traj = a.size() / 2;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].vehicle.motor_thrust_max_N, b[i].vehicle.motor_thrust_max_N);  // seeded: reproducible
    const double thrust = a[i].vehicle.motor_thrust_max_N;
    EXPECT_GE(thrust, 10.0 * 0.95);
    EXPECT_LE(thrust, 10.0 * 1.05);
    for (const ModelStep& m : a[i].disturbances.model_steps) {
      if (m.t_s != 0.0) continue;  // the case's own payload step
      if (m.kind == ModelStep::Kind::kMass) {
        EXPECT_LE(std::abs(m.mass_delta_kg), 0.1 * 2.0);
      }
      if (m.kind == ModelStep::Kind::kInertia) {
        EXPECT_LE(std::abs(m.inertia_delta_fraction), 0.2);
      }
    }
    // Sample k of the circle is sample k of the helix.
    if (i < per_traj) {
      EXPECT_EQ(a[i].vehicle.drag_Ns_per_m, a[i + per_traj].vehicle.drag_Ns_per_m);
    }
  }
  // The samples differ from one another (a constant draw would pass the bounds checks).
  EXPECT_NE(a[1].vehicle.motor_thrust_max_N, a[2].vehicle.motor_thrust_max_N);
}

TEST(ScenarioSet, MotorLagAndDelaySamplesStayInTheirRangesAndLeaveTheOtherDrawsAlone) {
  ScenarioSetSpec spec = Spec(16);
  spec.vehicle.motor_dynamics.time_constant_s = 0.025;
  spec.vehicle.computation_delay_periods = 1;
  const std::vector<Scenario> plain = BuildScenarioSet(spec);
  spec.monte_carlo.motor_time_constant_pct = 40.0;
  spec.monte_carlo.computation_delay_extra_periods = 2;
  const std::vector<Scenario> varied = BuildScenarioSet(spec);
  ASSERT_EQ(plain.size(), varied.size());
  std::set<int> delays;
  std::set<double> taus;
  for (std::size_t i = 0; i < varied.size(); ++i) {
    const VehicleParams& v = varied[i].vehicle;
    EXPECT_GE(v.motor_dynamics.time_constant_s, 0.025 * 0.6);
    EXPECT_LE(v.motor_dynamics.time_constant_s, 0.025 * 1.4);
    EXPECT_GE(v.computation_delay_periods, 1);
    EXPECT_LE(v.computation_delay_periods, 3);
    delays.insert(v.computation_delay_periods);
    taus.insert(v.motor_dynamics.time_constant_s);
    // Draws 0..3 (mass, inertia, drag, motor limit) are those of the set without the new keys.
    EXPECT_EQ(v.drag_Ns_per_m, plain[i].vehicle.drag_Ns_per_m);
    EXPECT_EQ(v.motor_thrust_max_N, plain[i].vehicle.motor_thrust_max_N);
  }
  // 16 samples of three equally likely delays: all three appear (P(miss one) < 3 (2/3)^16 = 0.5 %;
  // the draws are seeded, so this is a fixed outcome, checked once).
  EXPECT_EQ(delays.size(), 3u);
  EXPECT_GT(taus.size(), 10u);
  EXPECT_EQ(varied[0].vehicle.motor_dynamics.time_constant_s, 0.025);  // the nominal vehicle is not varied
}

TEST(ScenarioSet, SignedUnitIsUniformOnMinusOneOne) {
  // 4000 draws: the mean of U(-1, 1) has std 1/sqrt(3 * 4000) ~ 0.009; 0.04 is over 4 sigma.
  double sum = 0.0, lo = 1.0, hi = -1.0;
  for (int k = 0; k < 1000; ++k) {
    for (int d = 0; d < 4; ++d) {
      const double x = SignedUnit(5, k, d);
      sum += x;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
  EXPECT_NEAR(sum / 4000.0, 0.0, 0.04);
  EXPECT_GE(lo, -1.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_LT(lo, -0.99);
  EXPECT_GT(hi, 0.99);
}

}  // namespace
}  // namespace quadsmc::tuning

namespace quadsmc::tuning {
namespace {

TEST(ScenarioSet, DefaultConfigSetsRoundTripThroughTheScenarioWriterBitIdentically) {
  // GIVEN the embedded default's training and held-out sets (with the held-out
  // Monte-Carlo vehicle samples, whose drag differs from the nominal vehicle)
  const TuningConfig c = ReadTuningConfig("");
  std::vector<Scenario> all = BuildScenarioSet(c.training);
  const std::vector<Scenario> held_out = BuildScenarioSet(c.validation);
  ASSERT_EQ(held_out.size(), 12u);  // 2 trajectories x 2 cases x (nominal + 2 samples)
  EXPECT_NE(held_out[1].vehicle.drag_Ns_per_m, c.validation.vehicle.drag_Ns_per_m) << "mc0 has its own drag";
  all.insert(all.end(), held_out.begin(), held_out.end());
  SimulationOptions o;
  o.record_log = true;
  for (Scenario s : all) {
    SCOPED_TRACE(s.name);
    s.gains = c.start;
    // WHEN written (as gains.yaml carries them) and read back
    const std::string text = io::ScenarioToYaml(s);
    const Scenario b = io::ParseScenario(io::LoadYamlString(text, "set.yaml"), "set.yaml", "");
    // THEN the simulation is bit-identical: metrics, log and final state
    testing_util::ExpectBitIdentical(Simulate(s, o), Simulate(b, o), s.name);
  }
}

}  // namespace
}  // namespace quadsmc::tuning
