#include "apps/calibrate_command.h"

#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "apps/calibrate_options_file.h"
#include "apps/calibrate_run.h"
#include "quadsmc/io/input_error.h"

namespace quadsmc::apps {

Command AddCalibrateCommand(CLI::App& app) {
  struct Flags {
    CalibrateOptions options;
    std::string options_file;
    std::string bias;
    std::string loss;
    bool no_tag_offset{false};
    bool range_scale{false};
    double anchor_prior_scale{1.0};
    double min_initial_rest_s{1.0};
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Estimate UWB anchor positions, range biases and IMU biases, or identify the vehicle, from a flight-log folder");
  cmd->add_option("--log", f->options.log_dir, "Flight-log folder (imu.csv, uwb.csv, anchors.yaml, truth.csv, ...)")
      ->required();
  cmd->add_option("--out", f->options.out_path, "Calibration YAML to write")->required();
  CLI::Option* method_opt =
      cmd->add_option("--method", f->options.method,
                      "auto (default: from the folder's files), survey, imu-static, flight, vehicle")
          ->check(CLI::IsMember({"", "auto", "survey", "imu-static", "flight", "vehicle"}));
  cmd->add_option("--report", f->options.report_path, "Markdown report (default: next to --out)");
  CLI::Option* options_opt =
      cmd->add_option("--options", f->options_file,
                      "YAML file setting any option of any method (sections survey, imu_static, flight, vehicle; see "
                      "docs/calibration.md); the flags below override it");
  CLI::Option* bias_opt = cmd->add_option(
      "--bias", f->bias,
      "Range-bias model (survey and flight): none, shared, per-anchor (default: the survey chooses it from the "
      "data by cross-validation; the flight uses shared unless the options file sets flight.select_model)");
  CLI::Option* loss_opt = cmd->add_option("--loss", f->loss, "Robust loss (survey and flight): huber (default), cauchy, none");
  CLI::Option* scale_opt =
      cmd->add_flag("--range-scale", f->range_scale, "Survey: also estimate a range scale shared by all anchors");
  CLI::Option* tag_opt =
      cmd->add_flag("--no-tag-offset", f->no_tag_offset,
                    "Survey and flight: do not estimate a correction to the tag lever arm (forces the model)");
  CLI::Option* prior_opt =
      cmd->add_option("--anchor-prior-scale", f->anchor_prior_scale,
                      "Multiply anchors.yaml sigmas (survey and flight; smaller holds the priors tighter; 0 frees the anchors)")
          ->check(CLI::NonNegativeNumber);
  CLI::Option* rest_opt =
      cmd->add_option("--min-initial-rest-s", f->min_initial_rest_s,
                      "imu-static: shortest initial rest accepted [s] (its length is detected; default 1)")
          ->check(CLI::PositiveNumber);
  // The flag's old name, hidden: refused with a line that names the new one.
  CLI::Option* old_rest_opt = cmd->add_option("--min-initial-rest", f->min_initial_rest_s)->group("");
  return Command{cmd, [=]() {
                   if (old_rest_opt->count() > 0) {
                     throw io::InputError("command line", 0, "--min-initial-rest",
                                          "renamed to --min-initial-rest-s [s]");
                   }
                   CalibrateOptions o = f->options;
                   if (options_opt->count() > 0) ApplyOptionsFile(f->options_file, o);
                   if (method_opt->count() > 0) o.method = f->options.method;
                   if (bias_opt->count() > 0) o.survey.bias = o.flight.bias = ParseBiasModel(f->bias);
                   // Naming the model on the command line forces it: no selection.
                   if (bias_opt->count() > 0 || tag_opt->count() > 0)
                     o.survey.select_model = o.flight.select_model = false;
                   if (loss_opt->count() > 0) o.survey.loss = o.flight.loss = ParseRobustLoss(f->loss);
                   if (scale_opt->count() > 0) o.survey.estimate_scale = f->range_scale;
                   if (tag_opt->count() > 0)
                     o.survey.estimate_tag_offset = o.flight.estimate_tag_offset = !f->no_tag_offset;
                   if (prior_opt->count() > 0) {
                     o.survey.anchor_prior_sigma_scale = o.flight.anchor_prior_sigma_scale = f->anchor_prior_scale;
                   }
                   if (rest_opt->count() > 0) o.imu_static.min_initial_rest_s = f->min_initial_rest_s;
                   const CalibrateSummary s = RunCalibrate(o);
                   std::cout << "calibrate (" << s.method << "): wrote " << s.out_path << " and " << s.report_path
                             << "\n";
                   for (const auto& w : s.warnings) std::cout << "warning: " << w << "\n";
                   return kExitSuccess;
                 }};
}

}  // namespace quadsmc::apps
