// End-to-end tests of the `quadsmc` program: exit codes, files written, and
// the one-line errors of INTERFACES.md section 4.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code;
  std::string out, err;
};

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::path(testing::TempDir()) / ("quadsmc_cli_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CommandResult Quadsmc(const std::string& args) {
  // ctest runs each test in its own process, possibly in parallel: name the
  // folder after the test and the call so that no two processes share it.
  static int n = 0;
  const fs::path dir = TempDir(std::string(testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                               std::to_string(++n));
  const std::string cmd = std::string(QUADSMC_BIN) + " " + args + " >" + (dir / "out").string() + " 2>" +
                          (dir / "err").string();
  const int status = std::system(cmd.c_str());
  return CommandResult{WEXITSTATUS(status), Slurp(dir / "out"), Slurp(dir / "err")};
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* sub : {"simulate", "reproduce", "calibrate", "export"}) {
    const CommandResult r = Quadsmc(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("--"), std::string::npos) << sub;
  }
}

TEST(Cli, SimulateWritesMetricsLogAndPlots) {
  const fs::path out = TempDir("sim") / "helix";
  const CommandResult r = Quadsmc("simulate --scenario helix --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json m = nlohmann::json::parse(Slurp(out / "metrics.json"));
  EXPECT_FALSE(m["diverged"].get<bool>());
  EXPECT_NEAR(m["position"]["x"]["mae"].get<double>(), 1.0, 1e-9);  // p_d(0) - p(0) = 1 m in x
  // log.csv: header plus 100 Hz rows over 20 s.
  std::ifstream log(out / "log.csv");
  std::string line;
  int rows = -1;
  while (std::getline(log, line)) ++rows;
  EXPECT_EQ(rows, 2000);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* png : {"position.png", "errors.png", "attitude.png", "sliding.png", "inputs.png", "path3d.png"}) {
      EXPECT_GT(fs::file_size(out / png), 1000u) << png;
    }
  }
}

TEST(Cli, SimulateAcceptsAGainsFileOfEitherController) {
  const fs::path out = TempDir("sim_pd");
  const CommandResult r = Quadsmc("simulate --scenario circle --gains " + std::string(QUADSMC_SOURCE_DIR) +
                        "/data/gains/paper_pd.yaml --no-plots --json --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["diverged"].get<bool>());
}

TEST(Cli, BadScenarioFailsWithOneLineAndWritesNothing) {
  const fs::path dir = TempDir("bad");
  std::ofstream(dir / "s.yaml") << "trajectory: {type: helix}\nvehicle: paper_table1\nduraton_s: 5\n";
  const fs::path out = dir / "out";
  const CommandResult r = Quadsmc("simulate --scenario " + (dir / "s.yaml").string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find((dir / "s.yaml").string() + ":3: field 'duraton_s': unknown field"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, BadGainsFileNamesItsField) {
  const fs::path dir = TempDir("badgains");
  std::ofstream(dir / "g.yaml") << "controller: smc\nouter:\n  c: [1, 1, .nan]\ninner: {}\n";
  const CommandResult r = Quadsmc("simulate --scenario helix --gains " + (dir / "g.yaml").string() + " --out " +
                        (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("g.yaml:3: field 'outer.c[2]'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Cli, MissingInputsFailCleanly) {
  const fs::path dir = TempDir("missing");
  CommandResult r = Quadsmc("calibrate --log " + (dir / "nope").string() + " --out " + (dir / "c.yaml").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(dir / "c.yaml"));
  r = Quadsmc("export --gains " + (dir / "nope.yaml").string() + " --out " + (dir / "fw").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nope.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "fw"));
  r = Quadsmc("simulate --out " + (dir / "x").string());  // --scenario is required
  EXPECT_NE(r.exit_code, 0);
}

TEST(Cli, ReproducePrintsThePaperTablesBesideOurs) {
  const CommandResult r = Quadsmc("reproduce");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Table 3"), std::string::npos);
  EXPECT_NE(r.out.find("Table 4"), std::string::npos);
  EXPECT_NE(r.out.find("| 1 | SMC + SMC | paper | 1.0000 | 1.0367"), std::string::npos);
}

}  // namespace
