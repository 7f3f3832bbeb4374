#include "quadsmc/tuning/evaluator.h"

#include <gtest/gtest.h>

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
