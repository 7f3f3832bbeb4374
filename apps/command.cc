#include "apps/command.h"

#include <exception>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/calibrate_command.h"
#include "apps/export_command.h"
#include "apps/reproduce_command.h"
#include "apps/simulate_command.h"
#include "apps/sweep_command.h"
#include "apps/tune_command.h"
#include "quadsmc/firmware/exporter.h"
#include "quadsmc/io/input_error.h"

namespace quadsmc::apps {
namespace {

// One line, whatever the message holds.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

}  // namespace

int RunWithExitCodes(const std::function<int()>& run, std::ostream& err) {
  try {
    return run();
  } catch (const io::InputError& e) {
    err << OneLine(e.what()) << "\n";
    return kExitBadInput;
  } catch (const firmware::ExportRefused& e) {
    err << "quadsmc: verification failed: " << OneLine(e.what()) << "\n";
    return kExitCheckFailed;
  } catch (const std::exception& e) {
    err << "quadsmc: error: " << OneLine(e.what()) << "\n";
    return kExitFailure;
  }
}

int Main(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"quadsmc: simulate, tune, calibrate and export an SO(3) sliding-mode quadrotor controller"};
  app.footer(kExitCodeHelp);
  app.require_subcommand(1);
  std::vector<Command> commands;
  commands.push_back(AddSimulateCommand(app));
  commands.push_back(AddReproduceCommand(app));
  commands.push_back(AddTuneCommand(app));
  commands.push_back(AddCalibrateCommand(app));
  commands.push_back(AddExportCommand(app));
  commands.push_back(AddSweepCommand(app));
  for (const Command& c : commands) c.parser->footer(kExitCodeHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e, out, err);  // --help, --version
    // A command-line mistake is bad input too: one line naming the flag.
    err << "command line: " << OneLine(e.what()) << " (quadsmc --help)\n";
    return kExitBadInput;
  }
  for (const Command& c : commands) {
    if (c.parser->parsed()) return RunWithExitCodes(c.run, err);
  }
  return kExitFailure;
}

}  // namespace quadsmc::apps
