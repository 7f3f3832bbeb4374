#include "quadsmc/tuning/search.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <gtest/gtest.h>

namespace quadsmc::tuning {
namespace {

// A smooth bowl with a known minimum at x* = (1.5, -0.7, 0.3), f(x*) = 0.2.
PointValue Bowl(const std::vector<double>& x) {
  const double a = x[0] - 1.5, b = x[1] + 0.7, c = x[2] - 0.3;
  return {0.2 + a * a + 2.0 * b * b + 0.5 * c * c + 0.3 * a * b, {}};
}

SearchProblem BowlProblem() {
  SearchProblem p;
  p.lower = {-3, -3, -3};
  p.upper = {3, 3, 3};
  p.start = {-2, 2, 2};
  p.function = Bowl;
  return p;
}

TEST(Search, FindsTheKnownOptimumOfASyntheticObjective) {
  SearchSettings s;
  s.seed = 7;
  s.stages = {{"GN_CRS2_LM", 400, 0, 1e-6, 0, 0, 0}, {"LN_BOBYQA", 300, 0, 1e-10, 0, 0, 0.05}};
  const SearchResult r = Search(BowlProblem(), s);
  // 1e-4: BOBYQA on a quadratic converges to xtol 1e-10 well inside its 300 evaluations;
  // 1e-4 leaves room for the stop rule without accepting a wrong basin (the box is 6 wide).
  EXPECT_NEAR(r.best_u[0], 1.5, 1e-4);
  EXPECT_NEAR(r.best_u[1], -0.7, 1e-4);
  EXPECT_NEAR(r.best_u[2], 0.3, 1e-4);
  EXPECT_NEAR(r.best.objective, 0.2, 1e-7);  // f is quadratic: error in f ~ |dx|^2
  EXPECT_LE(r.evaluations, 701);
  ASSERT_EQ(r.best_trace.size(), static_cast<std::size_t>(r.evaluations));
  for (std::size_t i = 1; i < r.best_trace.size(); ++i) EXPECT_LE(r.best_trace[i], r.best_trace[i - 1]);
}

TEST(Search, ConstrainedOptimumLiesOnTheActiveConstraint) {
  // min (x-2)^2 + (y-2)^2 s.t. x + y <= 2: optimum (1, 1), f = 2, constraint active.
  SearchProblem p;
  p.lower = {-3, -3};
  p.upper = {3, 3};
  p.start = {-1, -1};
  p.num_constraints = 1;
  p.function = [](const std::vector<double>& x) {
    return PointValue{(x[0] - 2) * (x[0] - 2) + (x[1] - 2) * (x[1] - 2), {(x[0] + x[1]) / 2.0 - 1.0}};
  };
  for (const char* alg : {"LN_COBYLA", "GN_ISRES"}) {
    SearchSettings s;
    s.seed = 3;
    if (std::string(alg) == "GN_ISRES") s.stages = {{alg, 3000, 0, 1e-8, 0, 0, 0}, {"LN_COBYLA", 500, 0, 1e-10, 0, 0, 0.05}};
    else s.stages = {{alg, 500, 0, 1e-10, 0, 0, 0.1}};
    const SearchResult r = Search(p, s);
    EXPECT_TRUE(r.stages[0].constrained) << alg;
    // The constraint holds up to NLopt's tolerance 1e-6 on g; COBYLA reaches the vertex to ~1e-4.
    EXPECT_LE(r.best.constraints[0], 1e-6) << alg;
    EXPECT_NEAR(r.best_u[0], 1.0, 1e-3) << alg;
    EXPECT_NEAR(r.best_u[1], 1.0, 1e-3) << alg;
  }
}

TEST(Search, SameSeedSameResultAndResumeReplaysExactly) {
  SearchSettings s;
  s.seed = 11;
  s.stages = {{"GN_CRS2_LM", 150, 0, 1e-6, 0, 0, 0}, {"LN_SBPLX", 80, 0, 1e-8, 0, 0, 0}};
  const SearchResult a = Search(BowlProblem(), s);
  const SearchResult b = Search(BowlProblem(), s);
  EXPECT_EQ(a.best_u, b.best_u);
  EXPECT_EQ(a.trace, b.trace);

  // GIVEN the first 100 evaluations of a run in a cache (as a history file would hold)
  EvaluationCache cache;
  SearchHooks record;
  int n = 0;
  record.record = [&](const HistoryEntry& e) {
    if (n++ < 100) cache[e.u] = e.value;
  };
  Search(BowlProblem(), s, record);
  // WHEN the search is run again with that cache
  int fresh = 0;
  SearchProblem counted = BowlProblem();
  counted.function = [&](const std::vector<double>& x) {
    ++fresh;
    return Bowl(x);
  };
  SearchHooks resume;
  resume.cache = &cache;
  const SearchResult c = Search(counted, s, resume);
  // THEN it retraces the same path: the same result, only the uncached points evaluated
  EXPECT_EQ(c.best_u, a.best_u);
  EXPECT_EQ(c.trace, a.trace);
  EXPECT_EQ(c.replayed, 100);
  EXPECT_EQ(fresh, a.evaluations - 100);
}

TEST(Search, StopFlagEndsTheSearchAndKeepsTheBest) {
  std::atomic<bool> stop{false};
  SearchProblem p = BowlProblem();
  int calls = 0;
  p.function = [&](const std::vector<double>& x) {
    if (++calls == 30) stop.store(true);
    return Bowl(x);
  };
  SearchSettings s;
  s.stages = {{"GN_CRS2_LM", 1000, 0, 0, 0, 0, 0}, {"LN_BOBYQA", 1000, 0, 0, 0, 0, 0}};
  SearchHooks h;
  h.stop = &stop;
  const SearchResult r = Search(p, s, h);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(calls, 30);
  EXPECT_EQ(r.evaluations, 30);
  EXPECT_EQ(r.stages.size(), 1u);
  EXPECT_LE(r.best.objective, Bowl(p.start).objective);
}

TEST(Search, RejectsUnknownAndGradientAlgorithms) {
  SearchSettings s;
  s.stages = {{"GN_NOT_AN_ALGORITHM", 10, 0, 0, 0, 0, 0}};
  EXPECT_THROW(Search(BowlProblem(), s), std::invalid_argument);
  s.stages = {{"LD_LBFGS", 10, 0, 0, 0, 0, 0}};
  EXPECT_THROW(Search(BowlProblem(), s), std::invalid_argument);
  EXPECT_TRUE(IsKnownAlgorithm("LN_BOBYQA"));
  EXPECT_FALSE(IsKnownAlgorithm("LN_BOBYQAX"));
}

// The convergence check's coordinate step: +-10 % of the box width here.
std::optional<std::vector<double>> BoxStep(const std::vector<double>& u, int i, int sign) {
  std::vector<double> w = u;
  w[static_cast<std::size_t>(i)] += sign * 0.6;
  if (w[static_cast<std::size_t>(i)] < -3 || w[static_cast<std::size_t>(i)] > 3) return std::nullopt;
  return w;
}

TEST(Search, ConvergenceCheckPassesAtAMinimumAndFailsWhereAStepStillHelps) {
  // GIVEN the bowl and a local stage that ends on its tolerance
  SearchProblem p = BowlProblem();
  p.neighbour = BoxStep;
  SearchSettings s;
  s.stages = {{"LN_BOBYQA", 300, 0, 1e-8, 0, 0, 0.05}};
  const SearchResult done = Search(p, s);
  // THEN no step improves, every probe is at least the optimum's cost, and the point is the minimum
  EXPECT_TRUE(done.convergence_checked);
  EXPECT_TRUE(done.converged);
  ASSERT_EQ(done.probes.size(), 3u);
  for (const CoordinateProbe& pr : done.probes) {
    EXPECT_TRUE(pr.in_box_minus && pr.in_box_plus);
    EXPECT_GE(pr.penalised_minus, done.best_penalised);
    EXPECT_GE(pr.penalised_plus, done.best_penalised);
  }
  EXPECT_EQ(done.polish_rounds, 0);

  // GIVEN a local stage cut off after 4 evaluations from the far corner, and no polish rounds
  SearchSettings cut = s;
  cut.stages = {{"LN_BOBYQA", 4, 0, 1e-8, 0, 0, 0.01}};
  cut.convergence_rounds = 0;
  const SearchResult early = Search(p, cut);
  // THEN the check says "not converged" and names an improving step of more than 0.1 %
  EXPECT_TRUE(early.convergence_checked);
  EXPECT_FALSE(early.converged);
  EXPECT_GE(early.improving_coordinate, 0);
  EXPECT_NE(early.improving_sign, 0);
  EXPECT_GT(early.improving_share, s.convergence_tolerance);

  // GIVEN the same cut-off stage with polish rounds allowed: the polish reruns from the
  // improving step until the check passes, and ends lower than without.
  SearchSettings polished = cut;
  polished.convergence_rounds = 20;
  const SearchResult later = Search(p, polished);
  EXPECT_TRUE(later.converged);
  EXPECT_GT(later.polish_rounds, 0);
  EXPECT_LT(later.best_penalised, early.best_penalised);
}

TEST(Search, RestartsStartFromDistinctCandidatesAndNeverLoseTheBest) {
  // Two basins: a deep one at x = 2 and a shallow one at x = -2 (a 1-D double well).
  SearchProblem p;
  p.lower = {-3};
  p.upper = {3};
  p.start = {-2.5};
  p.function = [](const std::vector<double>& x) {
    const double a = x[0] - 2.0, b = x[0] + 2.0;
    return PointValue{std::min(a * a, b * b + 0.5), {}};
  };
  SearchSettings s;
  s.seed = 11;
  // A local stage from -2.5 finds the shallow well; the global stage samples both.
  s.stages = {{"GN_CRS2_LM", 30, 0, 1e-6, 0, 0, 0}, {"LN_BOBYQA", 100, 0, 1e-10, 0, 0, 0.01}};
  s.restarts = 2;
  s.restart_distance = 0.2;
  const SearchResult r = Search(p, s);
  EXPECT_EQ(r.restarts, 2);
  ASSERT_EQ(r.stages.size(), 4u);
  EXPECT_NE(r.stages[2].algorithm.find("restart 1"), std::string::npos);
  // The deep well wins, to the local stage's tolerance (f quadratic: |dx| ~ sqrt(df)).
  EXPECT_NEAR(r.best_u[0], 2.0, 1e-4);
  for (std::size_t i = 1; i < r.best_trace.size(); ++i) EXPECT_LE(r.best_trace[i], r.best_trace[i - 1]);
}

TEST(Search, AWallClockLimitThatFiresIsReported) {
  // A limit every search exceeds (1 ns: the start evaluation alone takes longer), so
  // the outcome is certain on any machine: the stage is skipped and the flag is set.
  SearchSettings s;
  s.max_time_s = 1e-9;
  s.stages = {{"LN_BOBYQA", 100, 0, 1e-8, 0, 0, 0.05}};
  const SearchResult r = Search(BowlProblem(), s);
  EXPECT_TRUE(r.time_limited);
  EXPECT_NE(r.stages[0].stop_reason.find("time limit"), std::string::npos);
  SearchSettings none = s;
  none.max_time_s = 0.0;
  EXPECT_FALSE(Search(BowlProblem(), none).time_limited);
}

}  // namespace
}  // namespace quadsmc::tuning
