#include "quadsmc/tuning/evaluator.h"

#include <memory>
#include <span>
#include <thread>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "quadsmc/core/batch/batch_simulator.h"

#include "tests/common/trajectory_case.h"
#include "quadsmc/tuning/scenario_set.h"

namespace quadsmc::tuning {
namespace {

using test_support::Case;

// Six short runs of unequal cost (three trajectories x two cases), so that two
// threads finish them in a different order from one thread.
std::vector<Scenario> SixRuns() {
  ScenarioSetSpec spec;
  spec.vehicle.mass_kg = 2.0;
  spec.vehicle.inertia_B_kgm2 = Vec3d(1.25, 1.25, 2.5).asDiagonal();
  spec.trajectories = {Case("helix", PaperHelix(), 4.0), Case("circle", PaperVerticalCircle(), 3.0),
                       Case("rectangle", PaperRectangle(), 6.0)};
  DisturbanceCase payload{"payload", {}};
  payload.disturbances.model_steps.push_back({ModelStep::Kind::kMass, 1.0, 0.5, 0.0});
  spec.cases = {{"nominal", {}}, payload};
  return BuildScenarioSet(spec);
}

// Nine compatible runs (three trajectories x three cases, all 3 s), the shape of
// the default training set: a batch of eight and one run left over.
std::vector<Scenario> NineRuns() {
  ScenarioSetSpec spec;
  spec.vehicle.mass_kg = 2.0;
  spec.vehicle.inertia_B_kgm2 = Vec3d(1.25, 1.25, 2.5).asDiagonal();
  spec.trajectories = {Case("helix", PaperHelix(), 3.0), Case("circle", PaperVerticalCircle(), 3.0),
                       Case("rectangle", PaperRectangle(), 3.0)};
  DisturbanceCase payload{"payload", {}};
  payload.disturbances.model_steps.push_back({ModelStep::Kind::kMass, 1.0, 0.5, 0.0});
  DisturbanceCase lighter{"lighter", {}};
  lighter.disturbances.model_steps.push_back({ModelStep::Kind::kMass, 2.0, -0.3, 0.0});
  spec.cases = {{"nominal", {}}, payload, lighter};
  return BuildScenarioSet(spec);
}

TEST(Evaluator, EightRunsGoThroughTheBatchAndTheLoneNinthThroughSimulate) {
  // GIVEN nine batchable runs of one evaluation
  std::vector<Scenario> runs = NineRuns();
  ASSERT_EQ(runs.size(), 9u);
  SmcGains gains;
  gains.outer.k = Vec3d(2.0, 2.5, 3.0);
  for (Scenario& s : runs) s.gains = gains;
  ASSERT_TRUE(BatchUnsupportedReason(runs[0]).empty());
  // WHEN the evaluator scores them
  const Evaluator ev(NineRuns(), CostSettings{}, ConstraintSettings{}, SmcGains{}, 2);
  const Evaluation e = ev.Evaluate(gains);
  // THEN the first eight are the lanes of one batch and the ninth is the scalar run,
  // bit for bit (a padded batch of one would agree with Simulate() to 1e-9 only)
  const std::vector<SimulationResult> batch = SimulateBatch(std::span<const Scenario>(runs.data(), 8));
  ASSERT_EQ(e.runs.size(), 9u);
  for (std::size_t i = 0; i < 8; ++i) {
    for (int a = 0; a < 3; ++a) EXPECT_EQ(e.runs[i].metrics.position[a].iae, batch[i].metrics.position[a].iae) << i;
  }
  const SimulationResult lone = Simulate(runs[8]);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(e.runs[8].metrics.position[a].iae, lone.metrics.position[a].iae);
  EXPECT_EQ(e.runs[8].metrics.inputs[0].isci, lone.metrics.inputs[0].isci);
}

TEST(Evaluator, ConcurrentEvaluationsInOneArenaGiveTheSerialResults) {
  // GIVEN two evaluators sharing one arena of two threads (as the tuner's concurrent searches do)
  const auto arena = std::make_shared<tbb::task_arena>(2);
  const Evaluator a(NineRuns(), CostSettings{}, ConstraintSettings{}, SmcGains{}, 2, nullptr, arena);
  const Evaluator b(SixRuns(), CostSettings{}, ConstraintSettings{}, SmcGains{}, 2, nullptr, arena);
  SmcGains g1, g2;
  g1.outer.k = Vec3d(2.0, 2.5, 3.0);
  g2.outer.c = Vec3d(1.5, 1.5, 2.0);
  const double serial_a = a.Evaluate(g1).penalised, serial_b = b.Evaluate(g2).penalised;
  // WHEN both are evaluated at once, several times, from two threads
  std::vector<double> got_a(4), got_b(4);
  std::thread t1([&] {
    for (double& v : got_a) v = a.Evaluate(g1).penalised;
  });
  std::thread t2([&] {
    for (double& v : got_b) v = b.Evaluate(g2).penalised;
  });
  t1.join();
  t2.join();
  // THEN every result is the serial one, exactly
  for (double v : got_a) EXPECT_EQ(v, serial_a);
  for (double v : got_b) EXPECT_EQ(v, serial_b);
}

TEST(Evaluator, BitIdenticalForOneAndTwoThreadsAndEveryAggregation) {
  ConstraintSettings cs;
  cs.limits = {{ConstraintKind::kMaxTilt, 0.5}, {ConstraintKind::kMaxMoment, 500.0}};
  SmcGains other;
  other.outer.k = Vec3d(2.0, 2.5, 3.0);
  for (Aggregation agg : {Aggregation::kMean, Aggregation::kWorst, Aggregation::kCvar}) {
    CostSettings cost;
    cost.aggregation = agg;
    const Evaluator one(SixRuns(), cost, cs, SmcGains{}, 1);
    const Evaluator two(SixRuns(), cost, cs, SmcGains{}, 2);
    const Evaluation a = one.Evaluate(other);
    const Evaluation b = two.Evaluate(other);
    // Exact equality on purpose: the claim is bit-identity, not closeness.
    EXPECT_EQ(a.objective, b.objective);
    EXPECT_EQ(a.constraints, b.constraints);
    EXPECT_EQ(a.penalised, b.penalised);
    ASSERT_EQ(a.runs.size(), 6u);
    for (std::size_t i = 0; i < a.runs.size(); ++i) EXPECT_EQ(a.runs[i].cost, b.runs[i].cost) << i;
    EXPECT_EQ(a.mean_terms, b.mean_terms);
  }
}

TEST(Evaluator, ReferenceGainsScoreOneOnEveryRatioTermAndConstraintsFollowTheLimits) {
  CostSettings cost;
  cost.floors = {1e-12, 1e-12, 1e-12, 1e-12};  // no floor binds: every ratio is exactly 1 at the reference
  ConstraintSettings cs;
  cs.limits = {{ConstraintKind::kMaxTilt, 10.0 * M_PI / 180.0}, {ConstraintKind::kMaxThrust, 100.0}};
  const Evaluator ev(SixRuns(), cost, cs, SmcGains{}, 2);
  const Evaluation e = ev.Evaluate(SmcGains{});
  for (const RunOutcome& r : e.runs) {
    ASSERT_FALSE(r.diverged);
    // position, attitude, late: ratios of the reference to itself.
    for (int t : {0, 1, 6}) EXPECT_DOUBLE_EQ(r.terms.values[t], 1.0);
  }
  // The helix start needs ~38 deg of tilt: the 10 deg limit is violated, and g is the relative excess.
  double worst_tilt = 0.0;
  for (const RunOutcome& r : e.runs) worst_tilt = std::max(worst_tilt, r.metrics.max_tilt_rad);
  EXPECT_NEAR(e.constraints[0], worst_tilt / (10.0 * M_PI / 180.0) - 1.0, 1e-12);
  EXPECT_GT(e.constraints[0], 0.0);
  EXPECT_LT(e.constraints[1], 0.0);  // 100 m g of thrust is never reached
  EXPECT_DOUBLE_EQ(e.violation, e.constraints[0]);
  EXPECT_DOUBLE_EQ(e.penalised, e.objective + cs.penalty_weight * e.violation);
}

}  // namespace
}  // namespace quadsmc::tuning
