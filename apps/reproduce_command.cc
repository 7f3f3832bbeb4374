#include "apps/reproduce_command.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <CLI/CLI.hpp>

#include "apps/paper_tables.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/plots.h"
#include "quadsmc/io/results_io.h"
#include "quadsmc/io/scenario_io.h"

namespace quadsmc::apps {
namespace {

std::string F(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4f", v);
  return b;
}
std::string G(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// `o.out_dir` here is the staging folder (RunReproduce), or "" for no files.
SimulationResult RunAndKeep(const Scenario& sc, const ReproduceOptions& o, const std::string& folder) {
  SimulationOptions so;
  so.record_log = !o.out_dir.empty();
  SimulationResult r = Simulate(sc, so);  // not const: returned by move
  if (!o.out_dir.empty()) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(o.out_dir) / folder;
    io::WriteFileAtomic((dir / "metrics.json").string(), io::MetricsToJson(r).dump(2) + "\n");
    io::WriteFileAtomic((dir / "log.csv").string(), io::LogToCsv(r.log));
    if (o.plots) io::WriteSimulationPlots(dir.string(), folder, sc.trajectory.attitude_only());
  }
  return r;
}

void Table3(const PaperTables& paper, const ReproduceOptions& o, bool printed, std::ostream& md) {
  const Scenario base = io::ReadScenario(printed ? "attitude_printed" : "attitude");
  md << "\n### Table 3: inner loop alone, " << (printed ? "printed eq. (35) (det = -1, improper)" : "proper R_d = Rz(pi t) Rx(-pi/2)")
     << ", " << base.duration_s << " s\n\n";
  md << "| Case | source | IAE e_R1 | IAE e_R2 | IAE e_R3 | ISE e_R1 | ISE e_R2 | ISE e_R3 | ISCI u2 | ISCI u3 | ISCI u4 |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (int c = 0; c < 4; ++c) {
    Scenario sc = base;
    SmcGains g = std::get<SmcGains>(sc.gains);
    const PaperInnerGains& table2 = paper.table2[c];
    g.inner.beta.setConstant(table2.beta);
    g.inner.lambda.setConstant(table2.lambda);
    g.inner.gamma.setConstant(table2.gamma);
    sc.gains = g;
    const SimulationResult r = RunAndKeep(sc, o, std::string(printed ? "table3_printed_case" : "table3_case") + std::to_string(c + 1));
    md << "| " << c + 1 << " | paper |";
    const PaperAttitudeRow& table3 = paper.table3[c];
    for (const auto* cells : {&table3.iae_eR, &table3.ise_eR, &table3.isci_u}) {
      for (double v : *cells) md << " " << F(v) << " |";
    }
    md << "\n| " << c + 1 << " | quadsmc |";
    for (int i = 0; i < 3; ++i) md << " " << F(r.metrics.attitude[i].iae) << " |";
    for (int i = 0; i < 3; ++i) md << " " << F(r.metrics.attitude[i].ise) << " |";
    for (int i = 1; i < 4; ++i) md << " " << G(r.metrics.inputs[i].isci) << " |";
    md << "\n";
  }
}

void Table4(const PaperTables& paper, const ReproduceOptions& o, std::ostream& md) {
  md << "\n### Table 4: helix with model uncertainty (Case 1) and disturbances (Case 2)\n\n";
  md << "| Case | controller | source | MAE x | IAE x | ISE x | MAE y | IAE y | ISE y | MAE z | IAE z | ISE z |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (int c = 1; c <= 2; ++c) {
    for (const char* ctrl : {"pd", "smc"}) {
      Scenario sc = io::ReadScenario(c == 1 ? "helix_case1" : "helix_case2");
      if (std::string(ctrl) == "pd") sc.gains = io::ReadGainsFile("paper_pd").gains;
      const SimulationResult r = RunAndKeep(sc, o, "table4_case" + std::to_string(c) + "_" + ctrl);
      const std::string name = std::string(ctrl) == "pd" ? "PD + PD" : "SMC + SMC";
      md << "| " << c << " | " << name << " | paper |";
      const PaperHelixRow& p = paper.Helix(c, ctrl);
      for (int i = 0; i < 3; ++i) md << " " << F(p.mae_m[i]) << " | " << F(p.iae_ms[i]) << " | " << F(p.ise_m2s[i]) << " |";
      md << "\n| " << c << " | " << name << " | quadsmc" << (r.diverged ? " (diverged)" : "") << " |";
      for (int i = 0; i < 3; ++i) {
        const ErrorIndices& e = r.metrics.position[i];
        md << " " << F(e.mae) << " | " << F(e.iae) << " | " << F(e.ise) << " |";
      }
      md << "\n";
    }
  }
}

std::string F2(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

void Table7Cells(const std::array<double, 3>& settle, const std::array<double, 3>& lo, const std::array<double, 3>& hi,
                 const std::array<double, 3>& share_pct, const std::array<double, 3>& std_dev, std::ostream& md) {
  for (int i = 0; i < 3; ++i) md << " " << (std::isnan(settle[i]) ? std::string("never") : F2(settle[i])) << " |";
  for (int i = 0; i < 3; ++i) md << " (" << F2(lo[i]) << ", " << F2(hi[i]) << ") |";
  for (int i = 0; i < 3; ++i) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", share_pct[i]);
    md << " " << b << "% |";
  }
  for (int i = 0; i < 3; ++i) md << " " << F(std_dev[i]) << " |";
  md << "\n";
}

// Section 5.2 in experiment mode: the helix flown on estimated state.
void Table7(const PaperTables& paper, const ReproduceOptions& o, std::ostream& md) {
  md << "\n### Table 7: helix on estimated state (Section 5.2), Case 1 nominal, Case 2 disturbed\n\n"
     << "Scenarios data/scenarios/experiment_helix_{smc,pd}[_case2].yaml, seed 1: UWB 100 Hz (4 anchors, "
        "0.018 m^2), MPU6000 IMU 1 kHz, complementary-filter attitude. Errors are true p_d - p over the whole "
        "20 s (settling: last exit from +-0.2 m). `ekf_position` is the paper's chain (range KF, "
        "multilateration, EKF position update); `ekf_ranges` fuses each range in the EKF. Gains: paper_smc / "
        "paper_pd, and for SMC also experiment_smc (tuned on estimated state by "
        "data/tuning/estimated_state.yaml).\n\n";
  md << "| Case | controller | source | settle x [s] | settle y | settle z | range x [m] | range y | range z "
        "| within 0.2 m x | y | z | std x [m] | std y | std z |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (int c = 1; c <= 2; ++c) {
    for (const char* ctrl : {"smc", "pd"}) {
      const std::string name = std::string("experiment_helix_") + ctrl + (c == 2 ? "_case2" : "");
      const std::string label = std::string(ctrl) == "pd" ? "PD + PD" : "SMC + SMC";
      const PaperExperimentRow& p = paper.Experiment(c, ctrl);
      md << "| " << c << " | " << label << " | paper |";
      Table7Cells(p.settle_s, p.min_m, p.max_m, p.within_pct, p.std_m, md);
      // SMC also flies the gains tuned on estimated state (data/gains/experiment_smc.yaml) with the
      // tightly coupled filter: the Table-4-fit gains are too stiff for it (docs/estimation.md).
      const bool smc = std::string(ctrl) == "smc";
      for (int v = 0; v < (smc ? 3 : 2); ++v) {
        const EstimatorKind kind = v == 0 ? EstimatorKind::kEkfPosition : EstimatorKind::kEkfRanges;
        Scenario sc = io::ReadScenario(name);
        sc.estimation.estimator = kind;
        if (v == 2) sc.gains = io::ReadGainsFile("experiment_smc").gains;
        const std::string kname = std::string(kind == EstimatorKind::kEkfPosition ? "ekf_position" : "ekf_ranges") +
                                  (v == 2 ? ", experiment_smc gains" : "");
        const SimulationResult r =
            RunAndKeep(sc, o, "table7_" + name.substr(18) + "_" + (v == 2 ? "ekf_ranges_tuned" : kname));
        std::array<double, 3> settle{}, lo{}, hi{}, share{}, sd{};
        for (int i = 0; i < 3; ++i) {
          const ErrorIndices& e = r.metrics.position[i];
          settle[i] = e.settling_time_s;
          lo[i] = e.min;
          hi[i] = e.max;
          share[i] = 100.0 * e.share_within_band;
          sd[i] = e.std_dev;
        }
        md << "| " << c << " | " << label << " | quadsmc " << kname << (r.diverged ? " (diverged)" : "") << " |";
        Table7Cells(settle, lo, hi, share, sd, md);
      }
    }
  }
}

void Figures(const ReproduceOptions& o, std::ostream& md) {
  md << "\n### Figures 4-6: nominal tracking (SMC + SMC)\n\n";
  md << "| trajectory | MAE x | MAE y | MAE z | RMS x 2nd half | RMS y 2nd half | RMS z 2nd half | max tilt [deg] | max abs u2 [N m] |\n";
  md << "|---|---|---|---|---|---|---|---|---|\n";
  for (const char* name : {"helix", "circle", "rectangle"}) {
    const SimulationResult r = RunAndKeep(io::ReadScenario(name), o, std::string("figure_") + name);
    md << "| " << name << (r.diverged ? " (diverged)" : "") << " |";
    for (int i = 0; i < 3; ++i) md << " " << F(r.metrics.position[i].mae) << " |";
    for (int i = 0; i < 3; ++i) md << " " << F(r.metrics.position[i].rms_last_half) << " |";
    md << " " << F(r.metrics.max_tilt_rad * 180.0 / M_PI) << " | " << G(r.metrics.inputs[1].max_abs) << " |\n";
  }
}

}  // namespace

int RunReproduce(const ReproduceOptions& options, std::ostream& out) {
  // With --out, every run is written into a staging folder beside it, renamed
  // into place once reproduce.md is written.
  std::optional<io::StagedFolder> staged;
  ReproduceOptions o = options;
  if (!options.out_dir.empty()) {
    staged.emplace(options.out_dir);
    o.out_dir = staged->path().string();
  }
  std::ostringstream md;
  md << "## Sections 4 and 5.2 of Xia, Cheng, Yao (Sensors 2017), reproduced by quadsmc\n\n"
     << "Gains: data/gains/paper_smc.yaml (Table 2 Case 2 inner loop; the paper gives no outer gains) and\n"
     << "data/gains/paper_pd.yaml (Table 6 set 3 outer loop). docs/reproduction.md explains every difference.\n";
  const PaperTables paper = ReadPaperTables();
  Table3(paper, o, false, md);
  if (o.printed_eq35) Table3(paper, o, true, md);
  Table4(paper, o, md);
  Figures(o, md);
  Table7(paper, o, md);
  if (staged) {
    io::WriteFileAtomic(staged->File("reproduce.md"), md.str());
    staged->Commit();
  }
  out << md.str();
  return kExitSuccess;
}

Command AddReproduceCommand(CLI::App& app) {
  auto opts = std::make_shared<ReproduceOptions>();
  CLI::App* cmd = app.add_subcommand("reproduce", "Run every Section 4 simulation and the Section 5.2 experiment on estimated state; print Tables 3, 4 and 7 beside the paper's");
  cmd->add_option("--out", opts->out_dir,
                  "Optional folder for reproduce.md and one sub-folder per run (replaced whole, atomically)");
  cmd->add_flag("--printed-eq35", opts->printed_eq35, "Also run Table 3 with the printed, improper eq. (35) matrix");
  cmd->add_flag("--plots", opts->plots, "With --out, also draw the plots of every run");
  return Command{cmd, [opts]() { return RunReproduce(*opts, std::cout); }};
}

}  // namespace quadsmc::apps
