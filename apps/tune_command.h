// `quadsmc tune`: gain tuning on a scenario set; writes gains.yaml and report.md.
#pragma once

#include <atomic>
#include <filesystem>
#include <iosfwd>
#include <string>

#include "apps/command.h"

namespace quadsmc::apps {

struct TuneOptions {
  std::string config;  ///< "" : the embedded default
  std::string out_dir;
  std::string vehicle;       ///< "" : the config's vehicle
  std::string calibration;   ///< "" : the config's calibration (if any)
  int threads{-1};           ///< -1: as the config says
  bool json{false};          ///< print summary.json to stdout
  bool resume{false};        ///< replay the checkpoint beside out_dir, else out_dir/history.txt
  bool progress{true};       ///< progress line when stderr is a terminal
  int checkpoint_every{50};  ///< evaluations between history checkpoints beside out_dir (0: none)
};

/// The folder beside `out_dir` (`.NAME.tune-checkpoint`) that holds the history
/// checkpoints of a run in progress; removed when the run writes `out_dir`.
std::filesystem::path TuneCheckpointFolder(const std::string& out_dir);

/// Runs the command; bad input throws io::InputError before anything is written.
/// `stop` (may be null) ends the search cleanly, keeping the best gains so far.
int RunTune(const TuneOptions& options, std::ostream& out, const std::atomic<bool>* stop);

/// Adds `tune` to the program's parser.
Command AddTuneCommand(CLI::App& app);

}  // namespace quadsmc::apps
