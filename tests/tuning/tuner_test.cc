#include "quadsmc/tuning/tuner.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "quadsmc/io/gains_io.h"
#include "quadsmc/tuning/report.h"

namespace quadsmc::tuning {
namespace {

// One scenario (a 6 s helix: the start transient and a few seconds of tracking),
// three outer gains, a short two-stage search.
std::string SmallProblem(const std::string& extra = "", const std::string& bounds = "lower: 0.3, upper: 8") {
  return "schema: quadsmc.tuning/1\n"
         "start_gains: paper_smc\n"
         "parameters:\n"
         "  - {gain: outer.c, " + bounds + "}\n"
         "  - {gain: outer.k, " + bounds + "}\n"
         "  - {gain: outer.eta, lower: 0.5, upper: 20}\n"
         "training:\n"
         "  trajectories:\n"
         "    - {scenario: helix, duration_s: 6}\n"
         "constraints: {max_tilt_deg: 40, max_thrust_ratio: 2.5}\n"
         "search:\n"
         "  seed: 5\n"
         "  stages:\n"
         "    - {algorithm: GN_CRS2_LM, max_evaluations: 40}\n"
         "    - {algorithm: LN_COBYLA, max_evaluations: 25, initial_step: 0.05}\n"
         "report: {sensitivity: false, plots: false}\n" + extra;
}

TuningOutcome RunConfig(const std::string& text, int threads) {
  TuningRunOptions o;
  o.threads = threads;
  return RunTuning(ParseTuningConfig(text, "test.yaml", ""), o);
}

TEST(Tuner, SmallRealProblemImprovesHoldsBoundsAndConstraintsAndIsThreadCountInvariant) {
  const TuningOutcome one = RunConfig(SmallProblem(), 1);
  const TuningOutcome two = RunConfig(SmallProblem(), 2);
  // Tuned cost strictly below the start's (the start is feasible, so penalised = objective there).
  EXPECT_LT(one.smc.train_tuned.penalised, one.smc.train_start.penalised);
  // Bounds hold for every tuned gain.
  const auto& space = *one.smc.space;
  const auto v = space.ValuesOf(one.smc.tuned);
  for (int i = 0; i < space.size(); ++i) {
    EXPECT_GE(v[i], space.parameters()[i].lower * (1 - 1e-12)) << space.parameters()[i].Label();
    EXPECT_LE(v[i], space.parameters()[i].upper * (1 + 1e-12)) << space.parameters()[i].Label();
  }
  // Constraints hold: g <= 0 for tilt and thrust on the tuned gains.
  ASSERT_EQ(one.smc.train_tuned.constraints.size(), 2u);
  for (double g : one.smc.train_tuned.constraints) EXPECT_LE(g, 0.0);
  // Bit-identical for 1 and 2 threads: same points, same costs.
  EXPECT_EQ(one.threads, 1);
  EXPECT_EQ(two.threads, 2);
  EXPECT_EQ(one.smc.search.best_u, two.smc.search.best_u);
  EXPECT_EQ(one.smc.search.trace, two.smc.search.trace);
  EXPECT_EQ(one.smc.train_tuned.penalised, two.smc.train_tuned.penalised);

  // The written gains file reads back as the tuned gains (what simulate --gains does).
  const auto dir = std::filesystem::temp_directory_path() / "quadsmc_tuner_test";
  std::filesystem::remove_all(dir);
  WriteTuningOutputs(one, dir.string());
  const io::GainsFile back = io::ReadGainsFile((dir / "gains.yaml").string());
  EXPECT_EQ(std::get<SmcGains>(back.gains).outer.c, std::get<SmcGains>(one.smc.tuned).outer.c);
  EXPECT_TRUE(back.provenance["config_hash"]);
  EXPECT_TRUE(back.validation["beats_start"]);
  EXPECT_TRUE(std::filesystem::exists(dir / "report.md"));
  std::filesystem::remove_all(dir);
}

TEST(Tuner, CandidatesThatDivergeAreRankedAndReported) {
  // GIVEN a divergence tilt limit of 30 deg, below the 38 deg the paper's gains reach on
  // the helix start, and bounds wide enough that stiff candidates tilt further
  const std::string text = SmallProblem("divergence: {max_tilt_deg: 30}\n", "lower: 0.2, upper: 30");
  const TuningOutcome o = RunConfig(text, 2);
  // THEN the start diverges, some candidates diverge, and the search still finishes
  // with a completed run whose cost is finite and below the divergence penalty.
  EXPECT_EQ(o.smc.train_start.diverged_runs, 1);
  EXPECT_GT(o.diverged_candidates, 0);
  EXPECT_EQ(o.smc.train_tuned.diverged_runs, 0);
  EXPECT_LT(o.smc.train_tuned.objective, o.config.cost.divergence_penalty);
  const std::string md = ReportMarkdown(o, "");
  EXPECT_NE(md.find("diverged run during the search: " + std::to_string(o.diverged_candidates)), std::string::npos);
  EXPECT_NE(md.find("DIVERGED at"), std::string::npos);
}

}  // namespace
}  // namespace quadsmc::tuning
