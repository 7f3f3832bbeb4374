// `quadsmc simulate`: one scenario, metrics.json + log.csv + plots.
#pragma once

#include <iosfwd>
#include <string>

#include "apps/command.h"

namespace quadsmc::apps {

struct SimulateOptions {
  std::string scenario;  ///< file or built-in name
  std::string gains;     ///< optional gains file overriding the scenario's
  std::string out_dir;
  bool plots{true};
  double log_rate_hz{100.0};
  bool json{false};      ///< print metrics.json to stdout instead of the table
  /// Write DIR/flight_log/ also for a perfect-state scenario (default sensors;
  /// the controller still reads the true state). Always on for state: estimated.
  bool flight_log{false};
};

/// Runs the command; throws io::InputError on bad input before writing anything.
int RunSimulate(const SimulateOptions& options, std::ostream& out);

/// Adds `simulate` to the program's parser.
Command AddSimulateCommand(CLI::App& app);

}  // namespace quadsmc::apps
