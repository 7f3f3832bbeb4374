// End-to-end tests of the `quadsmc` program through the real binary: the exit
// codes of docs/cli.md for every sub-command, the one-line errors, and outputs
// that are all there or absent, also when the program is killed.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "quadsmc/core/estimation/random.h"
#include "tests/common/file_contents.h"
#include "tests/common/temp_root.h"

extern "C" char** environ;

namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code;
  std::string out, err;
};

fs::path TempDir(const std::string& name) { return quadsmc::test::FreshTempDir(name); }

CommandResult Quadsmc(const std::string& args) {
  // ctest runs each test in its own process, possibly in parallel: name the
  // folder after the test and the call so that no two processes share it.
  static int n = 0;
  const fs::path dir = TempDir(std::string(testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                               std::to_string(++n));
  const std::string cmd = std::string(QUADSMC_BIN) + " " + args + " >" + (dir / "out").string() + " 2>" +
                          (dir / "err").string();
  const int status = std::system(cmd.c_str());
  return CommandResult{WEXITSTATUS(status), quadsmc::test::FileBytes(dir / "out"),
                       quadsmc::test::FileBytes(dir / "err")};
}

TEST(Cli, EverySubcommandHasHelpWithTheExitCodes) {
  for (const char* sub : {"simulate", "reproduce", "tune", "calibrate", "export"}) {
    const CommandResult r = Quadsmc(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("--out"), std::string::npos) << sub;
    EXPECT_NE(r.out.find("Exit codes: 0 success; 1 anything else"), std::string::npos) << sub << r.out;
    EXPECT_NE(r.out.find("3 a result that fails its own check"), std::string::npos) << sub;
  }
}

TEST(Cli, CommandLineMistakesAreBadInputOnOneLine) {
  // GIVEN a missing required flag, an unknown flag, a bad value, no sub-command
  for (const char* args : {"simulate --out x", "simulate --scenario helix --out x --frobnicate",
                           "simulate --scenario helix --out x --log-rate-hz -3", "", "tune --out x --threads many",
                           "calibrate --out c.yaml", "export --out fw", "calibrate --log l --out c --method magic"}) {
    const CommandResult r = Quadsmc(args);
    // THEN exit 2 with one line on stderr
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("command line: ", 0), 0u) << r.err;
  }
}

TEST(Cli, BadInputOfEveryCommandExitsTwo) {
  const fs::path dir = TempDir("bad_every");
  std::ofstream(dir / "t.yaml") << "schema: quadsmc.tuning/1\nsearch:\n  stages: [{algorithm: LN_NOPE}]\n";
  std::ofstream(dir / "g.yaml") << "controller: smc\nouter: {c: [1, 1]}\n";
  fs::create_directories(dir / "log");
  std::ofstream(dir / "log" / "imu.csv") << "t,gyro_x\n0,abc\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"tune --no-progress --config " + (dir / "t.yaml").string() + " --out " + (dir / "o1").string(), "t.yaml:"},
      {"export --gains " + (dir / "g.yaml").string() + " --out " + (dir / "o2").string(), "g.yaml:"},
      {"calibrate --log " + (dir / "log").string() + " --out " + (dir / "o3" / "c.yaml").string(), "imu.csv"},
      {"simulate --scenario " + (dir / "nope.yaml").string() + " --out " + (dir / "o4").string(), "nope.yaml"},
      {"reproduce --out " + (dir / "t.yaml").string(), "t.yaml: exists and is not a folder"},
  };
  for (const auto& [args, needle] : cases) {
    const CommandResult r = Quadsmc(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  for (const char* o : {"o1", "o2", "o3", "o4"}) EXPECT_FALSE(fs::exists(dir / o)) << o;
}

TEST(Cli, AnOutputThatCannotBeWrittenExitsOne) {
  // GIVEN --out below a regular file: no folder can be made there
  const fs::path dir = TempDir("unwritable");
  std::ofstream(dir / "file") << "x";
  const CommandResult r = Quadsmc("simulate --scenario circle --no-plots --out " + (dir / "file" / "sub").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(Cli, ExportWhoseVerificationFailsExitsThree) {
  // GIVEN gains that tip the vehicle over on the helix (far too weak attitude loop)
  const fs::path dir = TempDir("export_fail");
  std::ofstream(dir / "bad.yaml") << "schema: quadsmc.gains/1\ncontroller: smc\n"
                                     "outer: {c: 8, k: 8, eta: 60, phi: 0.01}\n"
                                     "inner: {beta: 0.05, lambda: 0.05, gamma: 0.001, phi: 1.0, epsilon: 0.5}\n"
                                     "validation: {scenarios: [helix]}\n";
  // WHEN exported: refused, exit 3, nothing written
  CommandResult r = Quadsmc("export --gains " + (dir / "bad.yaml").string() + " --out " + (dir / "fw").string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_FALSE(fs::exists(dir / "fw"));
  // WHEN forced: written (the header says so), and the exit code still says the check failed
  r = Quadsmc("export --force --gains " + (dir / "bad.yaml").string() + " --out " + (dir / "fw").string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(fs::exists(dir / "fw" / "quadsmc_config.h"));
  // AND good gains export with exit 0
  r = Quadsmc("export --gains paper_smc --out " + (dir / "fw_ok").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"quadsmc_config.h", "quadsmc_control.h", "quadsmc_control.c", "quadsmc_manifest.json"}) {
    EXPECT_TRUE(fs::exists(dir / "fw_ok" / f)) << f;
  }
}

// A tuning config small enough for a test: 5 s scenarios, a few evaluations.
std::string SmallTuneConfig(int evaluations, const std::string& extra_parameters = "",
                            const std::string& extra_search = "") {
  return "schema: quadsmc.tuning/1\n"
         "parameters:\n"
         "  - {gain: outer.k, lower: 0.3, upper: 5}\n"
         "  - {gain: outer.c, lower: 0.3, upper: 5}\n" +
         extra_parameters +
         "training:\n"
         "  trajectories: [{scenario: circle, duration_s: 5}]\n"
         "validation:\n"
         "  trajectories: [{scenario: helix, duration_s: 5}]\n"
         "search:\n"
         "  stages: [{algorithm: LN_SBPLX, max_evaluations: " +
         std::to_string(evaluations) + "}]\n" + extra_search +
         "report: {sensitivity: false, plots: false}\n";
}

TEST(Cli, TuneExitsThreeWhenItsVerdictIsFail) {
  // GIVEN a search of one evaluation whose convergence check may take no step (only a step that
  // lowered the cost by 99 % would count): the start point itself, which cannot beat the start
  // gains (the verdict asks for strictly better)
  const fs::path dir = TempDir("tune_fail");
  std::ofstream(dir / "t.yaml") << SmallTuneConfig(1, "", "  convergence_rounds: 0\n  convergence_tolerance: 0.99\n");
  const CommandResult r =
      Quadsmc("tune --no-progress --config " + (dir / "t.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(quadsmc::test::FileBytes(dir / "out" / "gains.yaml").find("verdict: fail"), std::string::npos);
  // AND a search that improves passes with exit 0
  std::ofstream(dir / "t2.yaml") << SmallTuneConfig(12);
  const CommandResult ok =
      Quadsmc("tune --no-progress --config " + (dir / "t2.yaml").string() + " --out " + (dir / "out2").string());
  EXPECT_EQ(ok.exit_code, 0) << ok.out << ok.err;
  EXPECT_NE(quadsmc::test::FileBytes(dir / "out2" / "gains.yaml").find("verdict: pass"), std::string::npos);
}

TEST(Cli, SimulateWritesMetricsLogAndPlots) {
  const fs::path out = TempDir("sim") / "helix";
  const CommandResult r = Quadsmc("simulate --scenario helix --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json m = nlohmann::json::parse(quadsmc::test::FileBytes(out / "metrics.json"));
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

TEST(Cli, SimulateExcitationWritesAFlightLogForIdentification) {
  // GIVEN a vehicle file with motor lag, WHEN the 5 s excitation is flown
  const fs::path dir = TempDir("excitation");
  std::ofstream(dir / "v.yaml")
      << "name: v\nmass_kg: 1.3\narm_length_m: 0.17\ninertia_kgm2: [0.021, 0.026, 0.041]\n"
         "motors: {limits: true, thrust_min_N: 0.1, thrust_max_N: 7, time_constant_s: 0.03}\n";
  const fs::path out = dir / "out";
  const CommandResult r = Quadsmc("simulate --scenario excitation --duration-s 5 --seed 3 --vehicle " +
                                  (dir / "v.yaml").string() + " --no-plots --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("completed"), std::string::npos) << r.out;
  // THEN the folder has what identification and the survey read: one motor
  // command per 1 ms control step (t = 0 ... 4.999 s), one IMU sample per whole
  // 1 ms interval (the last, from 4.999 s, is not complete), a 100 Hz pose,
  // ranges and anchors.
  const auto rows = [](const fs::path& p) {
    std::ifstream in(p);
    std::string line;
    int n = -1;
    while (std::getline(in, line)) ++n;
    return n;
  };
  EXPECT_EQ(rows(out / "flight_log" / "imu.csv"), 4999);
  EXPECT_EQ(rows(out / "flight_log" / "motors.csv"), 5000);
  EXPECT_GE(rows(out / "flight_log" / "truth.csv"), 500);
  EXPECT_GT(rows(out / "flight_log" / "uwb.csv"), 1000);
  EXPECT_TRUE(fs::exists(out / "flight_log" / "anchors.yaml"));
  EXPECT_NE(quadsmc::test::FileBytes(out / "flight_log" / "log.yaml").find("arm_length_m: 0.17"), std::string::npos);
  // AND with --anchors the UWB part of the log is the given site's: its six anchors, not the paper's four
  const fs::path site = out.parent_path() / "site";
  const std::string survey =
      (fs::path(QUADSMC_SOURCE_DIR) / "examples" / "own_vehicle" / "my_site_survey.yaml").string();
  const CommandResult on_site =
      Quadsmc("simulate --scenario excitation --duration-s 5 --anchors " + survey + " --vehicle " +
              (dir / "v.yaml").string() + " --no-plots --out " + site.string());
  ASSERT_EQ(on_site.exit_code, 0) << on_site.err;
  const auto anchors = [](const fs::path& p) {
    const std::string text = quadsmc::test::FileBytes(p);
    int n = 0;
    for (std::size_t at = text.find("{id: "); at != std::string::npos; at = text.find("{id: ", at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(anchors(site / "flight_log" / "anchors.yaml"), 6);
  EXPECT_EQ(anchors(out / "flight_log" / "anchors.yaml"), 4);
  // and the same motion: the anchors change the ranges only
  EXPECT_EQ(quadsmc::test::FileBytes(site / "flight_log" / "motors.csv"),
            quadsmc::test::FileBytes(out / "flight_log" / "motors.csv"));
  // AND the excitation's options are refused for any other scenario, and a bad vehicle names its field.
  CommandResult bad = Quadsmc("simulate --scenario helix --seed 2 --out " + (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("field '--duration-s/--seed'"), std::string::npos) << bad.err;
  std::ofstream(dir / "bad.yaml") << "name: v\nmass_kg: -1\n";
  bad = Quadsmc("simulate --scenario excitation --vehicle " + (dir / "bad.yaml").string() + " --out " +
                (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("bad.yaml:2: field 'mass_kg'"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  bad = Quadsmc("simulate --scenario helix --anchors " + survey + " --out " + (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("field '--anchors'"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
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

// ---- all-or-nothing outputs under kill -9, and Ctrl-C for tune ----------

// Starts the program with `args` (no shell), stdout and stderr to files in `log_dir`.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& log_dir) {
  std::vector<std::string> all = {QUADSMC_BIN};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, (log_dir / "out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, (log_dir / "err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, QUADSMC_BIN, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

int Wait(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

// What a complete output of each command is.
using Check = std::function<::testing::AssertionResult(const fs::path&)>;

::testing::AssertionResult HasFiles(const fs::path& dir, const std::vector<std::string>& files) {
  for (const auto& f : files) {
    if (!fs::is_regular_file(dir / f) || fs::file_size(dir / f) == 0) {
      return ::testing::AssertionFailure() << dir << " exists but lacks " << f;
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult JsonParses(const fs::path& p) {
  if (!nlohmann::json::accept(quadsmc::test::FileBytes(p)))
    return ::testing::AssertionFailure() << p << " is not whole JSON";
  return ::testing::AssertionSuccess();
}

// GIVEN a command, WHEN it is killed with SIGKILL after a seeded random delay
// (`kills` times), THEN its target is absent or complete, every time; and a
// final run to the end leaves a complete target and no staging folder. The
// delays only choose where the kill lands: whatever the machine's speed,
// both outcomes are checked the same way.
void KillAtRandomPoints(const std::string& name, const std::vector<std::string>& args, const fs::path& target,
                        const Check& complete, int kills, double max_delay_s, unsigned seed) {
  const fs::path logs = TempDir("kill_logs_" + name);
  quadsmc::estimation::Rng rng(seed);
  for (int i = 0; i < kills; ++i) {
    const pid_t pid = Spawn(args, logs);
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(max_delay_s * rng.Uniform()));
    kill(pid, SIGKILL);
    Wait(pid);
    if (fs::exists(target)) {
      EXPECT_TRUE(complete(target)) << name << " kill " << i;
    }
  }
  const pid_t pid = Spawn(args, logs);
  ASSERT_GT(pid, 0);
  const int status = Wait(pid);
  ASSERT_TRUE(WIFEXITED(status)) << name;
  EXPECT_EQ(WEXITSTATUS(status), 0) << name << ": " << quadsmc::test::FileBytes(logs / "err");
  EXPECT_TRUE(complete(target)) << name;
  for (const auto& e : fs::directory_iterator(target.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find(".staging-"), std::string::npos) << e.path();
  }
}

TEST(Cli, OutputsAreAllThereOrAbsentAfterKillNine) {
  const fs::path dir = TempDir("kill");
  // simulate (with a flight log: many files in sub-folders)
  KillAtRandomPoints(
      "simulate", {"simulate", "--scenario", "experiment_helix_smc", "--no-plots", "--out", (dir / "sim").string()},
      dir / "sim",
      [](const fs::path& d) {
        auto r = HasFiles(d, {"metrics.json", "log.csv", "flight_log/imu.csv", "flight_log/uwb.csv",
                              "flight_log/anchors.yaml", "flight_log/truth.csv"});
        return r ? JsonParses(d / "metrics.json") : r;
      },
      4, 1.5, 13);
  // calibrate, on the flight log just written (single-file output)
  KillAtRandomPoints(
      "calibrate",
      {"calibrate", "--log", (dir / "sim" / "flight_log").string(), "--out", (dir / "cal" / "c.yaml").string()},
      dir / "cal" / "c.yaml",
      [](const fs::path& f) {
        if (!fs::exists(fs::path(f).replace_filename("c.report.md")))
          return ::testing::AssertionFailure() << "c.yaml without its report";
        const std::string y = quadsmc::test::FileBytes(f);
        if (y.find("anchors:") == std::string::npos) return ::testing::AssertionFailure() << "partial c.yaml";
        return ::testing::AssertionSuccess();
      },
      4, 1.5, 14);
  // export
  KillAtRandomPoints(
      "export", {"export", "--gains", "paper_smc", "--out", (dir / "fw").string()}, dir / "fw",
      [](const fs::path& d) {
        auto r = HasFiles(d, {"quadsmc_config.h", "quadsmc_control.h", "quadsmc_control.c", "quadsmc_manifest.json"});
        return r ? JsonParses(d / "quadsmc_manifest.json") : r;
      },
      4, 1.5, 15);
  // tune
  std::ofstream(dir / "t.yaml") << SmallTuneConfig(12);
  KillAtRandomPoints(
      "tune", {"tune", "--no-progress", "--config", (dir / "t.yaml").string(), "--out", (dir / "tune").string()},
      dir / "tune",
      [](const fs::path& d) {
        auto r = HasFiles(d, {"gains.yaml", "report.md", "summary.json", "history.txt", "convergence.csv"});
        return r ? JsonParses(d / "summary.json") : r;
      },
      4, 1.5, 16);
}

int HistoryPoints(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += !line.empty() && line[0] != '#';
  return n;
}

// The header lines and the set of distinct points of a history file.
std::set<std::string> HistoryPointSet(const fs::path& p) {
  std::ifstream in(p);
  std::set<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.insert(line);
  }
  return lines;
}

TEST(Cli, TuneStopsOnCtrlCWritesItsHistoryAndResumesFromIt) {
  const fs::path dir = TempDir("sigint");
  // Many more evaluations than it will reach before the Ctrl-C.
  std::ofstream(dir / "t.yaml") << SmallTuneConfig(120);
  const std::vector<std::string> args = {"tune",     "--no-progress",           "--threads", "1",
                                         "--config", (dir / "t.yaml").string(), "--out",     (dir / "tune").string()};
  const fs::path logs = TempDir("sigint_logs");
  const pid_t pid = Spawn(args, logs);
  ASSERT_GT(pid, 0);
  // Wait (polling, no deadline on the machine's speed) until a few points are in the staging history.
  const fs::path staging_history = dir / (".tune.staging-" + std::to_string(pid)) / "history.txt";
  while (HistoryPoints(staging_history) < 3) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, WNOHANG), 0)
        << "tune ended before the Ctrl-C: " << quadsmc::test::FileBytes(logs / "err");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGINT);
  const int status = Wait(pid);
  ASSERT_TRUE(WIFEXITED(status));
  // THEN it stops at the next evaluation, exit 1 (not finished), and writes a complete folder with the history
  EXPECT_EQ(WEXITSTATUS(status), 1) << quadsmc::test::FileBytes(logs / "err");
  EXPECT_NE(quadsmc::test::FileBytes(logs / "out").find("interrupted"), std::string::npos)
      << quadsmc::test::FileBytes(logs / "out");
  EXPECT_TRUE(HasFiles(dir / "tune", {"gains.yaml", "report.md", "summary.json", "history.txt"}));
  const std::string first_history = quadsmc::test::FileBytes(dir / "tune" / "history.txt");
  const int first_points = HistoryPoints(dir / "tune" / "history.txt");
  EXPECT_GE(first_points, 3);
  EXPECT_LT(first_points, 120);
  // WHEN resumed: the history is replayed (kept as its first lines) and the search goes on to its budget
  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  const pid_t pid2 = Spawn(resume, logs);
  const int status2 = Wait(pid2);
  ASSERT_TRUE(WIFEXITED(status2));
  EXPECT_NE(WEXITSTATUS(status2), 1) << quadsmc::test::FileBytes(logs / "err");
  const std::string second_history = quadsmc::test::FileBytes(dir / "tune" / "history.txt");
  EXPECT_EQ(second_history.substr(0, first_history.size()), first_history);
  EXPECT_GT(HistoryPoints(dir / "tune" / "history.txt"), first_points);
}

// Every line of gains.yaml but its wall time (how long the run took, not what it found).
std::string WithoutWallTime(const std::string& yaml) {
  std::istringstream in(yaml);
  std::string line, kept;
  while (std::getline(in, line)) {
    if (line.find("wall_time_s:") == std::string::npos) kept += line + "\n";
  }
  return kept;
}

TEST(Cli, TuneKilledResumesFromItsCheckpointToTheSameGains) {
  const fs::path dir = TempDir("kill_resume");
  // Two searches of each of two controllers; the kill comes once the contender's history has 5
  // checkpointed points, so the main controller's history is whole in the checkpoint and the
  // contender's is partial (about 5 of its 120-odd evaluations): both replay paths are exercised.
  std::ofstream(dir / "t.yaml") << SmallTuneConfig(60, "",
                                                   "compare:\n"
                                                   "  enabled: true\n"
                                                   "  searches: 2\n"
                                                   "  contenders:\n"
                                                   "    - start_gains: paper_pd\n"
                                                   "      parameters:\n"
                                                   "        - {gain: outer.kp, axes: all, lower: 0.5, upper: 20}\n"
                                                   "        - {gain: outer.kd, axes: all, lower: 0.5, upper: 20}\n"
                                                   "        - {gain: inner.kR, axes: all, lower: 2, upper: 500}\n");
  const auto args = [&](const std::string& out) {
    return std::vector<std::string>{"tune",
                                    "--no-progress",
                                    "--threads",
                                    "1",
                                    "--checkpoint-every",
                                    "5",
                                    "--config",
                                    (dir / "t.yaml").string(),
                                    "--out",
                                    (dir / out).string()};
  };
  const fs::path logs = TempDir("kill_resume_logs");
  // GIVEN the result of an uninterrupted run
  const int whole = Wait(Spawn(args("whole"), logs));
  ASSERT_TRUE(WIFEXITED(whole));
  ASSERT_NE(WEXITSTATUS(whole), 1) << quadsmc::test::FileBytes(logs / "err");
  EXPECT_FALSE(fs::exists(dir / ".whole.tune-checkpoint")) << "a finished run removes its checkpoint";
  // WHEN the same run is killed -9 once its first checkpoint is written
  const fs::path checkpoint = dir / ".tune.tune-checkpoint";  // beside --out, as docs/cli.md says
  const pid_t pid = Spawn(args("tune"), logs);
  ASSERT_GT(pid, 0);
  while (HistoryPoints(checkpoint / "history_pd.txt") < 5) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, WNOHANG), 0)
        << "tune ended before the kill: " << quadsmc::test::FileBytes(logs / "err");
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(pid, SIGKILL);
  const int killed = Wait(pid);
  ASSERT_TRUE(WIFSIGNALED(killed));
  // THEN no output folder, but a checkpoint of whole history lines
  EXPECT_FALSE(fs::exists(dir / "tune"));
  EXPECT_EQ(HistoryPoints(checkpoint / "history.txt"), HistoryPoints(dir / "whole" / "history.txt"));
  EXPECT_GE(HistoryPoints(checkpoint / "history_pd.txt"), 5);
  // AND a resumed run replays it and ends with the same gains and the same history as the uninterrupted one
  std::vector<std::string> resume = args("tune");
  resume.push_back("--resume");
  const int resumed = Wait(Spawn(resume, logs));
  ASSERT_TRUE(WIFEXITED(resumed));
  EXPECT_EQ(WEXITSTATUS(resumed), WEXITSTATUS(whole)) << quadsmc::test::FileBytes(logs / "err");
  EXPECT_EQ(WithoutWallTime(quadsmc::test::FileBytes(dir / "tune" / "gains.yaml")),
            WithoutWallTime(quadsmc::test::FileBytes(dir / "whole" / "gains.yaml")));
  // The history is a record of evaluated points, not an ordered log: a controller's
  // searches run side by side, and a point that a resumed search finds in the
  // replayed history is not evaluated (nor written) again. So the resumed history
  // holds the same points as the uninterrupted one, each once.
  EXPECT_EQ(HistoryPointSet(dir / "tune" / "history.txt"), HistoryPointSet(dir / "whole" / "history.txt"));
  EXPECT_EQ(HistoryPointSet(dir / "tune" / "history_pd.txt"), HistoryPointSet(dir / "whole" / "history_pd.txt"));
  EXPECT_NE(quadsmc::test::FileBytes(dir / "tune" / "report.md").find("replayed from the history file"),
            std::string::npos)
      << "the resumed run replays the checkpoint, not a fresh search";
  EXPECT_FALSE(fs::exists(checkpoint));
}

}  // namespace
