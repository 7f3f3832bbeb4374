#include "apps/sweep_command.h"

#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <ostream>

#include <CLI/CLI.hpp>

#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/sweep/mpi_runner.h"
#include "quadsmc/sweep/statistics.h"
#include "quadsmc/sweep/sweep.h"

namespace quadsmc::apps {

namespace fs = std::filesystem;

namespace {

struct Prepared {
  sweep::SweepConfig config;
  sweep::SweepOptions options;
};

Prepared Prepare(const SweepCommandOptions& o, bool under_mpi) {
  Prepared p;
  p.config = sweep::ReadSweepConfig(o.config.empty() ? "default" : o.config);
  if (!o.gains.empty()) {
    p.config.gains = io::ReadGainsFile(o.gains).gains;
    p.options.gains_note = o.gains + " (" + io::ControllerName(*p.config.gains) + ")";
  } else if (p.config.gains) {
    p.options.gains_note = "from the sweep config (" + io::ControllerName(*p.config.gains) + ")";
  } else {
    p.options.gains_note = "each scenario's own";
  }
  // Check every base scenario with the gains it will fly before any output.
  for (std::size_t i = 0; i < p.config.scenarios.size(); ++i) {
    Scenario s = p.config.scenarios[i];
    if (p.config.gains) s.gains = *p.config.gains;
    if (const std::string problem = ValidateScenario(s); !problem.empty()) {
      throw io::InputError(
          o.gains.empty() ? p.config.source : o.gains, 0, problem.substr(0, problem.find(':')),
          "with scenario '" + p.config.scenario_names[i] + "': " + problem.substr(problem.find(':') + 2));
    }
  }
  if (o.samples < 0) throw io::InputError("--samples", 0, "", "must be >= 1");
  if (o.samples > 0) p.config.samples = o.samples;
  if (p.config.samples > 2147483647L) throw io::InputError("--samples", 0, "", "at most 2147483647 samples");
  p.options.out_dir = o.out_dir;
  p.options.samples = p.config.samples;
  p.options.threads = o.threads > 0 ? o.threads : (under_mpi ? 1 : 0);
  p.options.plots = o.plots;
  p.options.progress = o.progress;
  p.options.engine = o.engine == "scalar" ? sweep::Engine::kScalar : sweep::Engine::kBatch;
  return p;
}

void PrintSummary(const sweep::SweepTotals& t, const std::string& out_dir, std::ostream& out) {
  const sweep::Interval ci = sweep::WilsonInterval(t.passed, t.samples);
  char line[256];
  std::snprintf(line, sizeof line, "%ld of %ld samples pass (%.2f %%, 95 %% CI %.2f-%.2f %%), %ld diverged\n", t.passed,
                t.samples, 100.0 * t.passed / t.samples, 100.0 * ci.lo, 100.0 * ci.hi, t.diverged);
  out << line << "wrote " << (fs::path(out_dir) / "samples.csv").string() << ", summary.json, report.md, worst/\n";
}

}  // namespace

int RunSweepCommand(const SweepCommandOptions& o, std::ostream& out) {
  const sweep::MpiSession mpi;
  if (!mpi.active()) {
    const Prepared p = Prepare(o, false);
    const sweep::SweepTotals t = sweep::RunSweep(p.config, p.options);
    PrintSummary(t, o.out_dir, out);
    return kExitSuccess;
  }
  // Every rank reads the config; all go on only if all could.
  Prepared p;
  std::exception_ptr failure;
  std::string error;
  try {
    p = Prepare(o, true);
  } catch (const std::exception& e) {
    failure = std::current_exception();
    error = e.what();
  }
  const bool all_ok = mpi.AllOk(!failure);
  const bool root_ok = mpi.AllOk(mpi.rank() != 0 || !failure);
  if (!all_ok) {
    // Rank 0 prints its line before the ranks meet at the session's end: once a
    // rank has exited non-zero the launcher may kill the others.
    if (mpi.rank() == 0) {
      if (!failure) {
        failure = std::make_exception_ptr(
            std::runtime_error("another rank could not read the sweep input (see its message)"));
      }
      return RunWithExitCodes([&]() -> int { std::rethrow_exception(failure); }, std::cerr);
    }
    // Every rank reads the same input: a rank speaks only when rank 0 could read it.
    if (failure && root_ok) std::cerr << "quadsmc: error: rank " << mpi.rank() << ": " << error << "\n";
    return kExitBadInput;
  }
  if (mpi.rank() == 0 && o.progress) {
    std::cerr << "sweep: " << mpi.size() << " MPI ranks, " << p.config.samples << " samples\n";
  }
  const sweep::SweepTotals t = sweep::RunSweepMpi(mpi, p.config, p.options);
  if (mpi.rank() == 0) PrintSummary(t, o.out_dir, out);
  return kExitSuccess;
}

Command AddSweepCommand(CLI::App& app) {
  auto opts = std::make_shared<SweepCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Robustness sweep of gains over sampled vehicles and conditions (threads; MPI under mpirun/srun)");
  cmd->add_option("--config", opts->config, "Sweep YAML (default: the built-in sweep over helix, circle, rectangle)");
  cmd->add_option("--gains", opts->gains, "Gains YAML or built-in name; overrides the config's gains");
  cmd->add_option("--out", opts->out_dir, "Output folder (written whole at the end, or not at all)")->required();
  cmd->add_option("--samples", opts->samples, "Number of samples (default: the config's)")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", opts->threads, "Threads per process (default: all cores; 1 per MPI rank)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--engine", opts->engine,
                  "batch: samples the batched engine supports fly in its SIMD lanes, the others with the scalar "
                  "simulator (default); scalar: every sample with the scalar simulator, as `simulate` replays it")
      ->check(CLI::IsMember({"batch", "scalar"}));
  cmd->add_flag("!--no-plots", opts->plots, "Do not run gnuplot");
  cmd->add_flag("!--no-progress", opts->progress, "No progress line on stderr");
  return Command{cmd, [opts]() { return RunSweepCommand(*opts, std::cout); }};
}

}  // namespace quadsmc::apps
