#include "apps/export_command.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <ostream>

#include <CLI/CLI.hpp>

#include "quadsmc/io/atomic_file.h"

namespace quadsmc::apps {

int RunExport(const firmware::ExportOptions& o, std::ostream& out) {
  // Verified and rendered in memory first; then the folder is written through
  // a staging folder and renamed into place (nothing is written when
  // verification refuses the export).
  const firmware::ExportResult r = firmware::BuildExport(o);
  io::WriteFolderAtomic(o.out_dir, r.files);
  for (const std::string& w : r.warnings) std::cerr << "warning: " << w << "\n";
  out << "scenario                 late pos RMS [m]  late |e_R| RMS  max tilt [deg]  SIL dp [m] (tol)      SIL dR "
         "[rad] (tol)    verdict\n";
  for (const auto& s : r.report.scenarios) {
    char line[256];
    std::snprintf(line, sizeof line, "%-24s %16.4f %15.4f %15.1f  %9.2e (%8.2e)  %9.2e (%8.2e)  %s\n",
                  s.scenario.c_str(), s.position_rms_last_half_m, s.attitude_rms_last_half,
                  s.max_tilt_rad * 180.0 / M_PI, s.sil.max_position_m, s.tolerance_position_m, s.sil.max_attitude_rad,
                  s.tolerance_attitude_rad, s.passed ? "pass" : "FAIL");
    out << line;
  }
  char crc[16];
  std::snprintf(crc, sizeof crc, "0x%08X", r.values_crc32);
  out << (r.report.passed() ? "verified: " : "WARNING: exported with --force although verification failed: ")
      << r.report.Summary() << "\n";
  out << "wrote " << o.out_dir << "/{quadsmc_config.h, quadsmc_control.h, quadsmc_control.c, quadsmc_manifest.json}, values crc32 "
      << crc << "\n";
  return r.report.passed() ? kExitSuccess : kExitCheckFailed;
}

Command AddExportCommand(CLI::App& app) {
  auto opts = std::make_shared<firmware::ExportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Verify SMC, PD or PID gains in software-in-the-loop and write C headers and the C controller for the firmware");
  cmd->add_option("--gains", opts->gains,
                  "Gains YAML (e.g. written by tune) or built-in name (paper_smc, paper_pd, paper_pid)")
      ->required();
  cmd->add_option("--calibration", opts->calibration, "Calibration YAML written by calibrate (anchors, IMU biases)");
  cmd->add_option("--vehicle", opts->vehicle, "Vehicle YAML or built-in name; default: the validation scenarios' vehicle");
  cmd->add_option("--estimation", opts->estimation,
                  "Scenario YAML (or a file with an estimation: section) whose estimation spec sets the header's "
                  "estimator values; default: the gains file's first state: estimated validation scenario, else the "
                  "EstimationSpec defaults");
  cmd->add_option("--out", opts->out_dir, "Output folder (replaced whole, atomically)")->required();
  cmd->add_flag("--force", opts->force,
                "Export even when verification fails (the header records it; the exit code is still 3)");
  return Command{cmd, [opts]() { return RunExport(*opts, std::cout); }};
}

}  // namespace quadsmc::apps
