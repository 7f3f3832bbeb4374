#include "apps/tune_command.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/sweep/mpi_run_exchange.h"
#include "quadsmc/sweep/mpi_runner.h"
#include "quadsmc/tuning/report.h"
#include "quadsmc/tuning/tuner.h"

namespace quadsmc::apps {

namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSigint(int) {
  g_stop.store(true);
  // A second Ctrl-C ends the program the usual way.
  std::signal(SIGINT, SIG_DFL);
}

namespace fs = std::filesystem;

bool IsHistoryFile(const fs::directory_entry& e) {
  const std::string name = e.path().filename().string();
  return e.is_regular_file() && name.rfind("history", 0) == 0 && e.path().extension() == ".txt";
}

/// The history files (history.txt, history_CONTROLLER.txt) of `dir`, sorted by name.
std::vector<fs::path> HistoryFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (IsHistoryFile(e)) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadWhole(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

fs::path TuneCheckpointFolder(const std::string& out_dir) {
  fs::path target = fs::absolute(fs::path(out_dir)).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // "out/" names the folder "out"
  return target.parent_path() / ("." + target.filename().string() + ".tune-checkpoint");
}

namespace {

/// Copies the histories growing in `staging` into `checkpoint`, each file
/// replaced atomically (a kill at any moment leaves the previous copy or this one).
/// Returns their total size, to skip copies when nothing was added.
std::uintmax_t WriteHistoryCheckpoint(const fs::path& staging, const fs::path& checkpoint, std::uintmax_t last_size) {
  std::vector<std::pair<std::string, std::string>> files;
  std::uintmax_t size = 0;
  for (const fs::path& f : HistoryFiles(staging)) {
    files.emplace_back((checkpoint / f.filename()).string(), ReadWhole(f));
    size += files.back().second.size();
  }
  if (size != last_size) io::WriteFilesAtomic(files);
  return size;
}

// Reads and checks the config (scenarios, gains, vehicle) before any file is written. Under an MPI launcher every
// rank reads it: returns the exit code of a rank that must stop quietly, or the code of rank 0's report; nullopt
// when every rank read it. A single process's failure is thrown.
std::optional<int> ReadConfigOnEveryRank(const TuneOptions& o, const sweep::MpiSession& mpi, bool spread,
                                         std::optional<tuning::TuningConfig>* read) {
  std::exception_ptr failure;
  try {
    *read = tuning::ReadTuningConfig(o.config, {o.vehicle, o.calibration});
    if (spread && o.resume) throw std::runtime_error("--resume runs in one process, not under an MPI launcher");
  } catch (const std::exception&) {
    failure = std::current_exception();
  }
  // Every rank reads the same input: rank 0 reports, the others stop quietly.
  // Rank 0 prints its line here, before the ranks meet at the session's end:
  // once a rank has exited non-zero the launcher may kill the others, so a line
  // printed after that meeting could be lost.
  if (spread && !mpi.AllOk(!failure)) {
    if (mpi.rank() != 0) return kExitBadInput;
    if (!failure) failure = std::make_exception_ptr(std::runtime_error("another MPI rank could not read the tuning input"));
    return RunWithExitCodes([&]() -> int { std::rethrow_exception(failure); }, std::cerr);
  }
  if (failure) std::rethrow_exception(failure);
  return std::nullopt;
}

void WarnIfCalibrationUnused(const tuning::TuningConfig& config, const sweep::MpiSession& mpi) {
  if (config.calibration_input && config.calibrated_trajectories == 0 && mpi.rank() == 0) {
    std::cerr << "warning: " << config.calibration_input->file
              << ": no trajectory of the config flies on estimated state, so the calibration changes no run "
                 "(gains.yaml still records it)\n";
  }
}

// Outputs (history included) grow in a staging folder beside --out, renamed
// into place at the end. A resumed run starts from the histories of the
// checkpoint a killed run left beside --out, else from those of the finished
// (or Ctrl-C interrupted) run in --out.
void SeedStagingHistories(const TuneOptions& o, const io::StagedFolder& staged, const fs::path& checkpoint) {
  std::error_code ec;
  if (o.resume) {
    const fs::path source = fs::is_directory(checkpoint, ec) ? checkpoint : fs::path(o.out_dir);
    for (const fs::path& previous : HistoryFiles(source)) {
      fs::copy_file(previous, staged.path() / previous.filename(), ec);
      if (ec) throw std::runtime_error(previous.string() + ": cannot read for --resume: " + ec.message());
    }
  } else {
    fs::remove_all(checkpoint, ec);  // a new run: the checkpoint of an older one no longer applies
  }
}

// The evaluations the progress line counts towards: every search of every controller (they run at the same time);
// restarts and the convergence checks come on top.
int EvaluationBudget(const tuning::TuningConfig& config) {
  int n = 0;
  for (const auto& s : config.search.stages) n += s.max_evaluations;
  const int controllers = 1 + (config.compare.enabled ? static_cast<int>(config.compare.contenders.size()) : 0);
  return n * config.Searches() * controllers;
}

// The search's progress callback: a history checkpoint every --checkpoint-every calls, and on a terminal the
// progress line. Its memory (calls counted, the last checkpoint's size) lives here, explicit.
struct TuneProgress {
  const TuneOptions& o;
  const tuning::TuningConfig& config;
  fs::path staging;
  fs::path checkpoint;
  bool tty{false};
  int budget{0};
  double last_print{-1.0};
  long calls{0};
  std::uintmax_t checkpoint_size{0};
  bool checkpoint_failed{false};

  void Report(int evals, double best, double elapsed) {
    // The checkpoint goes by the count of evaluations (never by the clock), so a
    // run writes the same checkpoints on any machine.
    ++calls;
    if (o.checkpoint_every > 0 && calls % o.checkpoint_every == 0 && !checkpoint_failed) {
      try {
        checkpoint_size = WriteHistoryCheckpoint(staging, checkpoint, checkpoint_size);
      } catch (const std::exception& e) {
        // A checkpoint protects the run; failing to write one must not end it.
        checkpoint_failed = true;
        std::cerr << "warning: no more history checkpoints: " << e.what() << "\n";
      }
    }
    if (!tty) return;
    if (elapsed - last_print < 0.2 && evals < budget) return;
    last_print = elapsed;
    const double left = config.search.max_time_s > 0.0 ? std::max(0.0, config.search.max_time_s - elapsed) : 0.0;
    std::fprintf(
        stderr, "\rtune: %d/%d evaluations, best cost %.5g, %.1f s elapsed%s   ", evals, budget, best, elapsed,
        config.search.max_time_s > 0.0 ? (", <= " + std::to_string(static_cast<int>(left)) + " s left").c_str() : "");
    std::fflush(stderr);
  }
};

bool AnySearchInterrupted(const tuning::TuningOutcome& outcome) {
  bool interrupted = outcome.smc.search.interrupted;
  for (const tuning::ControllerTuning& c : outcome.contenders) interrupted = interrupted || c.search.interrupted;
  return interrupted;
}

void PrintTuneSummary(const TuneOptions& o, const tuning::TuningConfig& config, const tuning::TuningOutcome& outcome,
                      bool interrupted, std::ostream& out) {
  const auto& t = outcome.smc;
  out << "tune " << config.name << ": " << t.search.evaluations << " evaluations on " << outcome.training_names.size()
      << " scenarios, " << outcome.threads << " thread(s), " << outcome.wall_time_s << " s"
      << (t.search.interrupted ? " (interrupted: best so far kept)" : "") << "\n";
  out << "training cost " << t.train_start.penalised << " -> " << t.train_tuned.penalised << "\n";
  out << "verdict: " << outcome.verdict << "\n";
  out << "converged: " << (t.converged ? "yes" : "no") << "\n";
  for (const auto& v : outcome.comparison) out << "comparison: " << v.text << "\n";
  out << "wrote " << (fs::path(o.out_dir) / "gains.yaml").string() << ", report.md, summary.json, history.txt\n";
  if (interrupted) out << "interrupted: run again with --resume to continue from history.txt\n";
}

}  // namespace

int RunTune(const TuneOptions& o, std::ostream& out, const std::atomic<bool>* stop) {
  // Under mpirun/srun every rank runs the same search; each evaluation's
  // scenario runs are spread over the ranks, and rank 0 alone writes.
  const sweep::MpiSession mpi;
  const bool spread = mpi.active() && mpi.size() > 1;
  std::optional<tuning::TuningConfig> read;
  if (const std::optional<int> code = ReadConfigOnEveryRank(o, mpi, spread, &read)) return *code;
  const tuning::TuningConfig& config = *read;
  WarnIfCalibrationUnused(config, mpi);
  tuning::TuningRunOptions run;
  run.threads = o.threads;
  run.stop = stop;
  run.resume = o.resume;
  const sweep::MpiRunExchange exchange(mpi);
  if (spread) {
    run.exchange = &exchange;
    // Every rank must take the same path through the search: a Ctrl-C seen by
    // one rank only would leave the others waiting, so the launcher ends the job.
    run.stop = nullptr;
    if (mpi.rank() == 0 && o.progress) {
      std::cerr << "tune: " << mpi.size() << " MPI ranks share each evaluation's "
                << config.training.trajectories.size() << "-trajectory scenario set\n";
    }
    if (mpi.rank() != 0) {
      tuning::RunTuning(config, run);
      return kExitSuccess;
    }
  }
  io::StagedFolder staged(o.out_dir);
  const fs::path checkpoint = TuneCheckpointFolder(o.out_dir);
  SeedStagingHistories(o, staged, checkpoint);
  run.history_path = staged.File("history.txt");
  TuneProgress progress{o, config, staged.path(), checkpoint};
  progress.tty = o.progress && isatty(fileno(stderr));
  progress.budget = EvaluationBudget(config);
  run.progress = [&progress](int evals, double best, double elapsed) { progress.Report(evals, best, elapsed); };
  const tuning::TuningOutcome outcome = tuning::RunTuning(config, run);
  if (progress.tty) std::fprintf(stderr, "\n");
  const std::string note = tuning::WriteTuningOutputs(outcome, staged.path().string());
  staged.Commit();
  std::error_code ec;
  fs::remove_all(checkpoint, ec);  // the histories are in --out now
  if (!note.empty()) std::cerr << "warning: " << note << "\n";
  const bool interrupted = AnySearchInterrupted(outcome);
  // The verdict written into gains.yaml: pass when the tuned gains beat the start gains.
  const int code = interrupted ? kExitFailure : outcome.beats_start ? kExitSuccess : kExitCheckFailed;
  if (o.json) {
    out << tuning::SummaryJson(outcome).dump(2) << "\n";
    return code;
  }
  PrintTuneSummary(o, config, outcome, interrupted, out);
  return code;
}

Command AddTuneCommand(CLI::App& app) {
  auto opts = std::make_shared<TuneOptions>();
  CLI::App* cmd =
      app.add_subcommand("tune", "Tune controller gains on a scenario set; writes gains.yaml and report.md");
  cmd->add_option("--config", opts->config, "Tuning config YAML (default: the embedded default, docs/tuning.md)");
  cmd->add_option("--out", opts->out_dir, "Output folder (replaced whole, atomically, at the end)")->required();
  cmd->add_option("--vehicle", opts->vehicle,
                  "Vehicle YAML or built-in name for every scenario (replaces the config's vehicle)");
  cmd->add_option("--calibration", opts->calibration,
                  "calibration.yaml (from calibrate): anchors, range noise and bias, IMU bias residuals for the "
                  "estimated-state scenarios (replaces the config's calibration)");
  cmd->add_option("--threads", opts->threads, "Threads (0: all cores; default: as the config says)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", opts->json, "Print summary.json to stdout instead of the summary lines");
  cmd->add_flag(
      "--resume", opts->resume,
      "Resume an earlier run with the same config (Ctrl-C interrupted: from OUT/history.txt; killed: from the "
      "checkpoint .OUT.tune-checkpoint beside OUT): replays its history, then continues to the same result");
  cmd->add_option("--checkpoint-every", opts->checkpoint_every,
                  "Copy the history beside OUT (.OUT.tune-checkpoint, atomically) every N evaluations, so --resume "
                  "survives a kill -9 (0: never)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("!--no-progress", opts->progress, "No progress line on the terminal");
  return Command{cmd, [opts]() {
                   g_stop.store(false);
                   std::signal(SIGINT, OnSigint);
                   return RunTune(*opts, std::cout, &g_stop);
                 }};
}

}  // namespace quadsmc::apps
