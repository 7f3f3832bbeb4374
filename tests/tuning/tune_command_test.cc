// End to end through the `tune` command: bad input writes nothing; a good run
// writes a gains file that `simulate --gains` accepts as it is.
#include "apps/tune_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "apps/command.h"
#include "apps/simulate_command.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "tests/common/temp_root.h"

namespace quadsmc::apps {
namespace {

namespace fs = std::filesystem;

fs::path WriteConfig(const fs::path& dir, const std::string& text) {
  fs::create_directories(dir);
  const fs::path p = dir / "tune.yaml";
  std::ofstream(p) << text;
  return p;
}

const char* kSmall =
    "schema: quadsmc.tuning/1\n"
    "parameters:\n"
    "  - {gain: outer.k, lower: 0.3, upper: 5}\n"
    "  - {gain: outer.c, lower: 0.3, upper: 5}\n"
    "training:\n"
    "  trajectories: [{scenario: circle, duration_s: 5}]\n"
    "validation:\n"
    "  trajectories: [{scenario: helix, duration_s: 5}]\n"
    "constraints: {max_tilt_deg: 40}\n"
    "search:\n"
    "  stages: [{algorithm: LN_SBPLX, max_evaluations: 15}]\n"
    "report: {sensitivity: true, plots: false}\n";

TEST(TuneCommand, BadConfigFailsWithFileLineFieldAndWritesNothing) {
  const fs::path dir = quadsmc::test::FreshTempDir("tune_cmd_bad");
  fs::remove_all(dir);
  std::string text = kSmall;
  text.replace(text.find("LN_SBPLX"), 8, "LN_NOPE");
  const fs::path cfg = WriteConfig(dir, text);
  TuneOptions o;
  o.config = cfg.string();
  o.out_dir = (dir / "out").string();
  o.progress = false;
  std::ostringstream out;
  try {
    RunTune(o, out, nullptr);
    FAIL() << "accepted an unknown algorithm";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(cfg.string() + ":11: field 'search.stages[0].algorithm'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(TuneCommand, WritesGainsThatSimulateAccepts) {
  const fs::path dir = quadsmc::test::FreshTempDir("tune_cmd_ok");
  fs::remove_all(dir);
  TuneOptions o;
  o.config = WriteConfig(dir, kSmall).string();
  o.out_dir = (dir / "out").string();
  o.progress = false;
  o.json = true;
  std::ostringstream out;
  // 15 evaluations may or may not beat the start gains on the held-out helix: exit 0 (verdict
  // pass) or 3 (fail, docs/cli.md); the outputs are complete either way, which is what this checks.
  const int code = RunTune(o, out, nullptr);
  ASSERT_TRUE(code == kExitSuccess || code == kExitCheckFailed) << code;
  EXPECT_NE(out.str().find("\"beats_start\""), std::string::npos);
  for (const char* f : {"gains.yaml", "report.md", "summary.json", "history.txt", "convergence.csv", "tracking.csv"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  // The held-out scenarios are in the gains file, inline, under the names of held_out_scenarios,
  // and each reads back with the scenario reader.
  const YAML::Node g = YAML::LoadFile((dir / "out" / "gains.yaml").string());
  const YAML::Node v = g["validation"];
  ASSERT_TRUE(v["scenarios"].IsSequence());
  ASSERT_EQ(v["scenarios"].size(), v["held_out_scenarios"].size());
  for (std::size_t i = 0; i < v["scenarios"].size(); ++i) {
    EXPECT_EQ(v["scenarios"][i]["name"].as<std::string>(), v["held_out_scenarios"][i].as<std::string>());
    const Scenario sc = io::ParseScenario(v["scenarios"][i]["scenario"], "gains.yaml", "");
    EXPECT_EQ(sc.duration_s, 5.0);  // the config's helix, shortened
  }
  EXPECT_TRUE(v["limits"]["max_tilt_deg"]);  // the limits export will check
  EXPECT_TRUE(v["vehicle"]["mass_kg"]);      // the controller's nominal vehicle
  SimulateOptions s;
  s.scenario = "circle";
  s.gains = (dir / "out" / "gains.yaml").string();
  s.out_dir = (dir / "sim").string();
  s.plots = false;
  std::ostringstream sim_out;
  EXPECT_EQ(RunSimulate(s, sim_out), 0);
  EXPECT_NE(sim_out.str().find("completed"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace quadsmc::apps
