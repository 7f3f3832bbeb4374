// `quadsmc sweep`: a robustness sweep of one set of gains over sampled
// vehicles and conditions; writes samples.csv, summary.json, report.md.
#pragma once

#include <iosfwd>
#include <string>

#include "apps/command.h"

namespace quadsmc::apps {

struct SweepCommandOptions {
  std::string config;  ///< "" : the embedded default (data/sweeps/default.yaml)
  std::string gains;   ///< "" : the config's gains, else each scenario's own
  std::string out_dir;
  long samples{0};  ///< 0: as the config says
  int threads{0};   ///< 0: all cores (one process); 1 per rank under MPI
  bool plots{true};
  bool progress{true};
  std::string engine{"batch"};  ///< "batch": SimulateBatch lanes where supported; "scalar": Simulate() only
};

/// Runs the sweep (across MPI ranks when started by an MPI launcher). Bad
/// input throws io::InputError before anything is written.
int RunSweepCommand(const SweepCommandOptions& options, std::ostream& out);

/// Adds `sweep` to the program's parser.
Command AddSweepCommand(CLI::App& app);

}  // namespace quadsmc::apps
