// quadsmc: design the flight controller of a quadrotor. Sub-commands live in
// apps/*_command.cc; this file only wires them and turns errors into exit codes.
#include <iostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/calibrate_command.h"
#include "apps/export_command.h"
#include "apps/reproduce_command.h"
#include "apps/simulate_command.h"
#include "apps/sweep_command.h"
#include "apps/tune_command.h"
#include "quadsmc/io/input_error.h"

int main(int argc, char** argv) {
  CLI::App app{"quadsmc: simulate, tune, calibrate and export an SO(3) sliding-mode quadrotor controller"};
  app.require_subcommand(1);
  std::vector<quadsmc::apps::Command> commands;
  commands.push_back(quadsmc::apps::AddSimulateCommand(app));
  commands.push_back(quadsmc::apps::AddReproduceCommand(app));
  commands.push_back(quadsmc::apps::AddTuneCommand(app));
  commands.push_back(quadsmc::apps::AddCalibrateCommand(app));
  commands.push_back(quadsmc::apps::AddExportCommand(app));
  commands.push_back(quadsmc::apps::AddSweepCommand(app));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const auto& c : commands) {
      if (c.parser->parsed()) return c.run();
    }
  } catch (const quadsmc::io::InputError& e) {
    std::cerr << "quadsmc: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "quadsmc: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
