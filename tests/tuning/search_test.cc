#include "quadsmc/tuning/search.h"

#include <cmath>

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

}  // namespace
}  // namespace quadsmc::tuning
