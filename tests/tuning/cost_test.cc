#include "quadsmc/tuning/cost.h"

#include <gtest/gtest.h>

namespace quadsmc::tuning {
namespace {

TEST(Aggregate, MeanWorstAndCvar) {
  const std::vector<double> c = {1.0, 4.0, 2.0, 3.0};
  EXPECT_DOUBLE_EQ(Aggregate(c, Aggregation::kMean, 0.0), 2.5);
  EXPECT_DOUBLE_EQ(Aggregate(c, Aggregation::kWorst, 0.0), 4.0);
  // alpha 0.5: mean of the worst half {4, 3}; alpha 0.75: the worst quarter {4}; alpha 0: the mean.
  EXPECT_DOUBLE_EQ(Aggregate(c, Aggregation::kCvar, 0.5), 3.5);
  EXPECT_DOUBLE_EQ(Aggregate(c, Aggregation::kCvar, 0.75), 4.0);
  EXPECT_DOUBLE_EQ(Aggregate(c, Aggregation::kCvar, 0.0), 2.5);
}

TEST(RunCost, ReferenceRunCostsTheSumOfItsWeightsAndDivergenceRanksByTime) {
  // GIVEN the paper's helix with the paper's gains as both run and reference
  Scenario s;
  s.trajectory = PaperHelix();
  s.vehicle.mass_kg = 2.0;
  s.vehicle.inertia_B_kgm2 = Vec3d(1.25, 1.25, 2.5).asDiagonal();
  s.duration_s = 6.0;
  const SimulationResult r = Simulate(s);
  ASSERT_FALSE(r.diverged);
  CostSettings cs;
  cs.floors = {1e-9, 1e-9, 1e-9, 1e-9};  // no floor may bind, so every ratio is exactly 1
  const RawIndices ref = RawIndicesOf(r, cs.tracking);
  CostTerms t;
  const double cost = RunCost(r, ref, cs, &t);
  // THEN the ratio terms are 1 and saturation/settling are their raw shares
  for (int i : {0, 1, 2, 3, 6}) EXPECT_DOUBLE_EQ(t.values[i], 1.0) << TermNames()[i];
  const auto w = cs.weights.AsArray();
  EXPECT_NEAR(cost, w[0] + w[1] + w[2] + w[3] + w[6] + w[4] * t.values[4] + w[5] * t.values[5], 1e-12);

  // A diverged run costs more than any finite run of reasonable gains, and more the earlier it fails.
  SimulationResult early, late;
  early.diverged = late.diverged = true;
  early.planned_duration_s = late.planned_duration_s = 10.0;
  early.diverged_at_s = 1.0;
  late.diverged_at_s = 9.0;
  const double c_early = RunCost(early, ref, cs, nullptr);
  const double c_late = RunCost(late, ref, cs, nullptr);
  EXPECT_GT(c_early, c_late);
  EXPECT_GE(c_late, cs.divergence_penalty);
  EXPECT_TRUE(std::isfinite(c_early));
}

}  // namespace
}  // namespace quadsmc::tuning
