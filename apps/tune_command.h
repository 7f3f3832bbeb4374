// `quadsmc tune`: gain tuning on a scenario set; writes gains.yaml and report.md.
#pragma once

#include <atomic>
#include <iosfwd>
#include <string>

#include "apps/command.h"

namespace quadsmc::apps {

struct TuneOptions {
  std::string config;   ///< "" : the embedded default
  std::string out_dir;
  std::string vehicle;      ///< "" : the config's vehicle
  std::string calibration;  ///< "" : the config's calibration (if any)
  int threads{-1};      ///< -1: as the config says
  bool json{false};     ///< print summary.json to stdout
  bool resume{false};   ///< replay OUT/history.txt if present
  bool progress{true};  ///< progress line when stderr is a terminal
};

/// Runs the command; bad input throws io::InputError before anything is written.
/// `stop` (may be null) ends the search cleanly, keeping the best gains so far.
int RunTune(const TuneOptions& options, std::ostream& out, const std::atomic<bool>* stop);

/// Adds `tune` to the program's parser.
Command AddTuneCommand(CLI::App& app);

}  // namespace quadsmc::apps
