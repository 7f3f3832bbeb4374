#include "apps/calibrate_command.h"

#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "apps/calibrate_run.h"

namespace quadsmc::apps {

Command AddCalibrateCommand(CLI::App& app) {
  struct Flags {
    CalibrateOptions options;
    std::string bias{"shared"};
    std::string loss{"huber"};
    bool no_tag_offset{false};
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Estimate UWB anchor positions, range biases and IMU biases from a flight-log folder");
  cmd->add_option("--log", f->options.log_dir, "Flight-log folder (imu.csv, uwb.csv, anchors.yaml, truth.csv, ...)")
      ->required();
  cmd->add_option("--out", f->options.out_path, "Calibration YAML to write")->required();
  cmd->add_option("--method", f->options.method, "auto (default: from the folder's files), survey, imu-static, flight")
      ->check(CLI::IsMember({"", "auto", "survey", "imu-static", "flight"}));
  cmd->add_option("--report", f->options.report_path, "Markdown report (default: next to --out)");
  cmd->add_option("--bias", f->bias, "Range-bias model: none, shared (default), per-anchor");
  cmd->add_option("--loss", f->loss, "Robust loss: huber (default), cauchy, none");
  cmd->add_flag("--range-scale", f->options.survey.estimate_scale, "Also estimate a range scale shared by all anchors");
  cmd->add_flag("--no-tag-offset", f->no_tag_offset, "Do not estimate a correction to the tag lever arm");
  cmd->add_option("--anchor-prior-scale", f->options.survey.anchor_prior_sigma_scale,
                  "Multiply anchors.yaml sigmas (smaller holds the priors tighter; 0 frees the anchors)")
      ->check(CLI::NonNegativeNumber);
  return Command{cmd, [f]() {
                   CalibrateOptions o = f->options;
                   o.survey.bias = ParseBiasModel(f->bias);
                   o.survey.loss = ParseRobustLoss(f->loss);
                   o.survey.estimate_tag_offset = !f->no_tag_offset;
                   const CalibrateSummary s = RunCalibrate(o);
                   std::cout << "calibrate (" << s.method << "): wrote " << s.out_path << " and " << s.report_path
                             << "\n";
                   for (const auto& w : s.warnings) std::cout << "warning: " << w << "\n";
                   return kExitSuccess;
                 }};
}

}  // namespace quadsmc::apps
