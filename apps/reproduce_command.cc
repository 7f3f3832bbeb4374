#include "apps/reproduce_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <CLI/CLI.hpp>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/plots.h"
#include "quadsmc/io/results_io.h"
#include "quadsmc/io/scenario_io.h"

namespace quadsmc::apps {
namespace {

// Table 2 of Xia et al. 2017: inner-loop gains (beta, lambda, gamma) of Cases 1-4.
constexpr double kTable2[4][3] = {{10, 1, 0.1}, {10, 5, 0.1}, {10, 1, 1}, {12, 1, 0.1}};
// Table 3: IAE e_R1..3, ISE e_R1..3, ISCI u2..u4 of Cases 1-4 (as printed).
constexpr double kTable3[4][9] = {
    {0.9682, 0.3469, 1.0215, 0.4407, 0.0845, 0.3788, 0.3028, 0.3809, 38.9353},
    {0.6981, 0.3435, 0.6408, 0.2748, 0.1024, 0.2152, 0.0275, 0.1890, 38.6488},
    {0.7641, 0.2911, 0.7862, 0.3699, 0.0791, 0.3035, 0.2422, 0.3760, 38.8503},
    {1.2993, 0.4847, 1.3257, 0.5999, 0.1073, 0.5238, 0.5210, 0.4912, 39.3407}};
// Table 4: MAE, IAE, ISE for x, y, z; rows Case 1 PD, Case 1 SMC, Case 2 PD, Case 2 SMC.
constexpr double kTable4[4][9] = {
    {1, 1.2819, 0.6831, 0.5441, 0.8947, 0.2843, 1.0052, 1.1981, 0.6336},
    {1, 1.0367, 0.6080, 0.2608, 0.3024, 0.0535, 1.0017, 1.0085, 0.5592},
    {1, 1.6168, 0.7109, 0.5465, 1.2783, 0.3123, 1.0052, 1.4237, 0.6357},
    {1, 1.1433, 0.6104, 0.2607, 0.4089, 0.0541, 1.0017, 1.0469, 0.5601}};

// Table 7 (Section 5.2, experiments): per axis x, y, z: settling time [s],
// error range min, max [m], share within +-0.2 m [%], standard deviation [m].
// Rows: Case 1 SMC, Case 1 PD, Case 2 SMC, Case 2 PD (as printed).
struct Table7Row {
  double settle[3], lo[3], hi[3], share_pct[3], std_dev[3];
};
constexpr Table7Row kTable7[4] = {
    {{3.39, 3.42, 4.49}, {-0.25, -0.41, -0.76}, {0.26, 0.31, 0.32}, {98.3, 95.6, 92.7}, {0.0921, 0.1006, 0.1353}},
    {{5.29, 5.30, 6.44}, {-0.31, -0.72, -0.78}, {0.32, 0.41, 0.42}, {94.3, 87.8, 89.4}, {0.09724, 0.1514, 0.1396}},
    {{3.43, 3.45, 4.53}, {-0.31, -0.43, -0.77}, {0.35, 0.33, 0.34}, {96.2, 93.8, 90.8}, {0.0935, 0.1018, 0.1364}},
    {{5.69, 5.68, 6.83}, {-0.38, -0.73, -0.79}, {0.45, 0.46, 0.53}, {88.0, 80.4, 78.2}, {0.1283, 0.1698, 0.1738}}};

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
  const SimulationResult r = Simulate(sc, so);
  if (!o.out_dir.empty()) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(o.out_dir) / folder;
    io::WriteFileAtomic((dir / "metrics.json").string(), io::MetricsToJson(r).dump(2) + "\n");
    io::WriteFileAtomic((dir / "log.csv").string(), io::LogToCsv(r.log));
    if (o.plots) io::WriteSimulationPlots(dir.string(), folder, sc.trajectory.attitude_only());
  }
  return r;
}

void Table3(const ReproduceOptions& o, bool printed, std::ostream& md) {
  const Scenario base = io::ReadScenario(printed ? "attitude_printed" : "attitude");
  md << "\n### Table 3: inner loop alone, " << (printed ? "printed eq. (35) (det = -1, improper)" : "proper R_d = Rz(pi t) Rx(-pi/2)")
     << ", " << base.duration_s << " s\n\n";
  md << "| Case | source | IAE e_R1 | IAE e_R2 | IAE e_R3 | ISE e_R1 | ISE e_R2 | ISE e_R3 | ISCI u2 | ISCI u3 | ISCI u4 |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (int c = 0; c < 4; ++c) {
    Scenario sc = base;
    SmcGains g = std::get<SmcGains>(sc.gains);
    g.inner.beta.setConstant(kTable2[c][0]);
    g.inner.lambda.setConstant(kTable2[c][1]);
    g.inner.gamma.setConstant(kTable2[c][2]);
    sc.gains = g;
    const SimulationResult r = RunAndKeep(sc, o, std::string(printed ? "table3_printed_case" : "table3_case") + std::to_string(c + 1));
    md << "| " << c + 1 << " | paper |";
    for (double v : kTable3[c]) md << " " << F(v) << " |";
    md << "\n| " << c + 1 << " | quadsmc |";
    for (int i = 0; i < 3; ++i) md << " " << F(r.metrics.attitude[i].iae) << " |";
    for (int i = 0; i < 3; ++i) md << " " << F(r.metrics.attitude[i].ise) << " |";
    for (int i = 1; i < 4; ++i) md << " " << G(r.metrics.inputs[i].isci) << " |";
    md << "\n";
  }
}

void Table4(const ReproduceOptions& o, std::ostream& md) {
  md << "\n### Table 4: helix with model uncertainty (Case 1) and disturbances (Case 2)\n\n";
  md << "| Case | controller | source | MAE x | IAE x | ISE x | MAE y | IAE y | ISE y | MAE z | IAE z | ISE z |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int row = 0;
  for (int c = 1; c <= 2; ++c) {
    for (const char* ctrl : {"pd", "smc"}) {
      Scenario sc = io::ReadScenario(c == 1 ? "helix_case1" : "helix_case2");
      if (std::string(ctrl) == "pd") sc.gains = io::ReadGainsFile("paper_pd").gains;
      const SimulationResult r = RunAndKeep(sc, o, "table4_case" + std::to_string(c) + "_" + ctrl);
      const std::string name = std::string(ctrl) == "pd" ? "PD + PD" : "SMC + SMC";
      md << "| " << c << " | " << name << " | paper |";
      for (double v : kTable4[row]) md << " " << F(v) << " |";
      md << "\n| " << c << " | " << name << " | quadsmc" << (r.diverged ? " (diverged)" : "") << " |";
      for (int i = 0; i < 3; ++i) {
        const ErrorIndices& e = r.metrics.position[i];
        md << " " << F(e.mae) << " | " << F(e.iae) << " | " << F(e.ise) << " |";
      }
      md << "\n";
      ++row;
    }
  }
}

std::string F2(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

void Table7Cells(const double settle[3], const double lo[3], const double hi[3], const double share_pct[3],
                 const double std_dev[3], std::ostream& md) {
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
void Table7(const ReproduceOptions& o, std::ostream& md) {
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
  int row = 0;
  for (int c = 1; c <= 2; ++c) {
    for (const char* ctrl : {"smc", "pd"}) {
      const std::string name = std::string("experiment_helix_") + ctrl + (c == 2 ? "_case2" : "");
      const std::string label = std::string(ctrl) == "pd" ? "PD + PD" : "SMC + SMC";
      const Table7Row& p = kTable7[row++];
      md << "| " << c << " | " << label << " | paper |";
      Table7Cells(p.settle, p.lo, p.hi, p.share_pct, p.std_dev, md);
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
        double settle[3], lo[3], hi[3], share[3], sd[3];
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
  Table3(o, false, md);
  if (o.printed_eq35) Table3(o, true, md);
  Table4(o, md);
  Figures(o, md);
  Table7(o, md);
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
