#include "quadsmc/tuning/tuner.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/tuning/report.h"
#include "quadsmc/tuning/scenario_set.h"
#include "tests/common/temp_root.h"

#include <yaml-cpp/yaml.h>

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
  const auto dir = quadsmc::test::FreshTempDir("tuner");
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

// The small problem with a held-out set and the comparison on: SMC and PD, two
// searches each, the same budget.
std::string ComparedProblem() {
  return SmallProblem(
      "validation:\n"
      "  trajectories:\n"
      "    - {scenario: circle, duration_s: 6}\n"
      "compare:\n"
      "  searches: 2\n"
      "  contenders:\n"
      "    - start_gains: paper_pd\n"
      "      parameters:\n"
      "        - {gain: outer.kp, lower: 1, upper: 100}\n"
      "        - {gain: outer.kd, lower: 0.5, upper: 40}\n"
      "        - {gain: inner.kR, lower: 2, upper: 500}\n");
}

// gains.yaml without the lines that say how the run went rather than what it found.
std::string WithoutWallTime(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.find("wall_time_s:") == std::string::npos) out += line + "\n";
  }
  return out;
}

TEST(Tuner, ComparisonIsFairDeterministicAndNeverReturnsWorseThanTheStart) {
  // GIVEN the compared problem run with 1 and with 2 threads
  const TuningOutcome one = RunConfig(ComparedProblem(), 1);
  const TuningOutcome two = RunConfig(ComparedProblem(), 2);
  // THEN gains.yaml is the same text bit for bit, apart from the wall time
  const std::string g1 = GainsFileText(one), g2 = GainsFileText(two);
  EXPECT_NE(g1, WithoutWallTime(g1));  // the filter removes something, so the check below means something
  EXPECT_EQ(WithoutWallTime(g1), WithoutWallTime(g2));
  EXPECT_EQ(SummaryJson(one)["comparison"], SummaryJson(two)["comparison"]);

  // AND every controller ran its 2 searches (seeds 5, 6) with the same stages
  ASSERT_EQ(one.contenders.size(), 1u);
  ASSERT_EQ(one.smc.runs.size(), 2u);
  ASSERT_EQ(one.contenders[0].runs.size(), 2u);
  EXPECT_EQ(one.smc.runs[1].seed, 6u);
  EXPECT_EQ(one.contenders[0].controller, "pd");
  for (const ControllerTuning* t : {&one.smc, &one.contenders[0]}) {
    // best <= median <= worst over the searches, and the returned gains are never worse
    // than the start on the held-out set (the guard), and each search was checked.
    EXPECT_LE(t->best, t->median);
    EXPECT_LE(t->median, t->worst);
    EXPECT_LE(t->valid_tuned->penalised, t->valid_start->penalised) << t->controller;
    for (const SearchRun& r : t->runs) {
      EXPECT_TRUE(r.search.convergence_checked);
      EXPECT_EQ(r.worse_than_start, r.valid_tuned->penalised > t->valid_start->penalised);
      EXPECT_EQ(r.worse_than_start, !r.why.empty());
    }
  }
  // AND the verdict follows the rule: significant exactly when the ranges do not overlap
  ASSERT_EQ(one.comparison.size(), 1u);
  const ComparisonVerdict& v = one.comparison[0];
  const bool apart = one.smc.worst < one.contenders[0].best || one.contenders[0].worst < one.smc.best;
  EXPECT_EQ(v.significant, apart);
  EXPECT_NE(v.text.find(apart ? "beyond the spread" : "no significant difference"), std::string::npos);
  // AND report.md and summary.json carry it
  const std::string md = ReportMarkdown(one, "");
  EXPECT_NE(md.find(v.text), std::string::npos);
  EXPECT_NE(md.find("converged: **"), std::string::npos);
  const nlohmann::json j = SummaryJson(one);
  EXPECT_EQ(j["comparison"]["controllers"].size(), 2u);
  EXPECT_EQ(j["comparison"]["verdicts"][0]["text"], v.text);
  EXPECT_EQ(j["comparison"]["controllers"][1]["median"].get<double>(), one.contenders[0].median);
  // AND gains.yaml says whether the returned gains passed the convergence check
  const YAML::Node g = YAML::Load(g1);
  const std::string conv = g["provenance"]["converged"].as<std::string>();
  EXPECT_EQ(conv, one.smc.converged ? "yes" : "no");
  EXPECT_FALSE(one.time_limited);
}

TEST(Tuner, ConvergedMeansNoSensitivityStepImprovesByMoreThanTheTolerance) {
  // GIVEN the small problem with the sensitivity table on
  const TuningOutcome o =
      RunConfig(SmallProblem("", "lower: 0.3, upper: 8")
                    .replace(SmallProblem().find("report: {sensitivity: false"), 28, "report: {sensitivity: true, "),
                2);
  ASSERT_EQ(o.sensitivity.size(), 3u);
  // THEN the report's sensitivity table agrees with the verdict: when converged, no
  // in-box +-10 % step lowers the penalised cost by more than 0.1 %.
  const double base = o.smc.train_tuned.penalised;
  const double tol = o.config.search.convergence_tolerance;
  bool improving = false;
  for (const SensitivityRow& r : o.sensitivity) {
    if (r.outside_bounds) continue;
    improving = improving || r.cost_minus < base * (1 - tol) || r.cost_plus < base * (1 - tol);
  }
  EXPECT_EQ(o.smc.converged, !improving);
}

TEST(Tuner, TunedGainsGeneraliseToScenariosTheTunerNeverSees) {
  // GIVEN gains tuned on a 6 s helix and a 6 s circle (held-out: the circle with a payload)
  std::string text = ComparedProblem();
  text.replace(text.find("    - {scenario: helix, duration_s: 6}\n"), 0, "    - {scenario: circle, duration_s: 6}\n");
  text.replace(text.find("    - {scenario: circle, duration_s: 6}\ncompare"), 47,
               "    - {scenario: circle, duration_s: 6}\n"
               "  cases: [{name: payload, disturbances: [{type: mass_step, t_s: 2, delta_kg: 0.3}]}]\n"
               "compare");
  const TuningOutcome o = RunConfig(text, 2);
  // AND scenarios neither set has: the rectangle (velocity corners), a waypoint path,
  // and the helix with a 0.3 kg payload step on a vehicle sample 8 % heavier
  ScenarioSetSpec unseen = o.config.training;
  unseen.trajectories.clear();
  for (const char* name : {"rectangle", "helix"}) {
    TrajectoryCase tc;
    const Scenario s = io::ReadScenario(name);
    tc.name = name;
    tc.trajectory = s.trajectory;
    tc.initial_state = s.initial_state;
    tc.duration_s = 8.0;
    unseen.trajectories.push_back(tc);
  }
  DisturbanceCase payload;
  payload.name = "payload";
  ModelStep step;
  step.t_s = 3.0;
  step.mass_delta_kg = 0.3;
  payload.disturbances.model_steps.push_back(step);
  unseen.cases = {DisturbanceCase{"nominal", {}}, payload};
  unseen.monte_carlo.samples = 1;
  unseen.monte_carlo.seed = 77;
  unseen.monte_carlo.mass_pct = 8;
  const Evaluator check(BuildScenarioSet(unseen), o.config.cost, o.config.constraints, o.config.reference, 2);
  // THEN for every controller the returned gains are no worse than its start there: a
  // tuning that only fitted its training helix would lose on the rectangle's corners.
  for (const ControllerTuning* t : {&o.smc, &o.contenders[0]}) {
    const Evaluation start = check.Evaluate(t->start);
    const Evaluation tuned = check.Evaluate(t->tuned);
    EXPECT_EQ(tuned.diverged_runs, 0) << t->controller;
    EXPECT_LE(tuned.penalised, start.penalised) << t->controller;
    // A returned search result (not the start) must beat the start there strictly.
    if (t->chosen >= 0) {
      EXPECT_LT(tuned.penalised, start.penalised) << t->controller;
    }
  }
  EXPECT_GE(o.smc.chosen, 0);  // the SMC tuning found gains that beat paper_smc on the held-out circle
}

TEST(Tuner, RealisticConfigTunesTheTwoKilogramVehicleWithMotorLimits) {
  // GIVEN the built-in realistic config at reduced size: one trajectory of 10 s, two
  // cases, one held-out trajectory with one vehicle sample, a short search
  TuningConfig c = ReadTuningConfig("realistic");
  EXPECT_EQ(c.training.vehicle.name, "quad_2kg_realistic");
  EXPECT_TRUE(c.training.vehicle.motor_limits_enabled);
  EXPECT_TRUE(c.compare.enabled);
  c.training.trajectories.resize(1);
  c.training.trajectories[0].duration_s = 10.0;
  c.training.cases.resize(2);
  c.validation.trajectories.resize(1);
  c.validation.trajectories[0].duration_s = 10.0;
  c.validation.monte_carlo.samples = 1;
  c.search.stages = {{"GN_ISRES", 30, 0, 1e-4, 0, 20, 0}, {"LN_COBYLA", 20, 0, 1e-3, 0, 0, 0.05}};
  c.search.restarts = 0;
  c.compare.searches = 1;
  TuningRunOptions opt;
  opt.threads = 2;
  const TuningOutcome o = RunTuning(c, opt);
  // THEN SMC, PD and PID are tuned on it, none returned worse than its start on the
  // held-out set, and the motors bound every command: thrust at most 4 x 9.8 N (+10 %
  // on the strongest held-out motor sample).
  ASSERT_EQ(o.contenders.size(), 2u);
  EXPECT_EQ(o.contenders[0].controller, "pd");
  EXPECT_EQ(o.contenders[1].controller, "pid");
  EXPECT_LT(o.smc.train_tuned.penalised, o.smc.train_start.penalised);
  for (const ControllerTuning* t : {&o.smc, &o.contenders[0], &o.contenders[1]}) {
    EXPECT_LE(t->valid_tuned->penalised, t->valid_start->penalised) << t->controller;
    for (const RunOutcome& r : t->valid_tuned->runs) {
      // 1e-9: the motor clamp is exact; the sum of four clamped thrusts rounds at ~1e-15 N.
      EXPECT_LE(r.metrics.inputs[0].max_abs, 4.0 * 9.8 * 1.1 + 1e-9) << t->controller;
    }
  }
  EXPECT_NE(ReportMarkdown(o, "").find("## The comparison"), std::string::npos);
}

}  // namespace
}  // namespace quadsmc::tuning
