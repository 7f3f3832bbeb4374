// The printed tables of Xia, Cheng and Yao (Sensors 2017) that `quadsmc reproduce` compares with,
// read from data/paper/xia2017_tables.yaml (compiled into the program).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace quadsmc::apps {

/// Table 2: inner-loop gains of one case (the same on every axis).
struct PaperInnerGains {
  double beta{0.0}, lambda{0.0}, gamma{0.0};
};

/// Table 3: one case of the attitude-only experiment.
struct PaperAttitudeRow {
  std::array<double, 3> iae_eR{}, ise_eR{}, isci_u{};  ///< e_R1..3; u2..u4
};

/// Table 4: one (case, controller) row of the helix with uncertainty.
struct PaperHelixRow {
  int case_number{0};
  std::string controller;                                 ///< "pd" or "smc"
  std::array<double, 3> mae_m{}, iae_ms{}, ise_m2s{};    ///< x, y, z
};

/// Table 7: one (case, controller) row of the experiment.
struct PaperExperimentRow {
  int case_number{0};
  std::string controller;
  std::array<double, 3> settle_s{}, min_m{}, max_m{}, within_pct{}, std_m{};
};

struct PaperTables {
  std::vector<PaperInnerGains> table2;     ///< Cases 1-4
  std::vector<PaperAttitudeRow> table3;    ///< Cases 1-4
  std::vector<PaperHelixRow> table4;
  std::vector<PaperExperimentRow> table7;

  /// The row of table 4 or 7 for a case and controller; throws std::out_of_range when absent.
  const PaperHelixRow& Helix(int case_number, const std::string& controller) const;
  const PaperExperimentRow& Experiment(int case_number, const std::string& controller) const;
};

/// Reads the built-in tables (strict: a malformed entry names its field).
PaperTables ReadPaperTables();
/// Reads tables from YAML text; `name` is used in error messages.
PaperTables ParsePaperTables(const std::string& yaml_text, const std::string& name);

}  // namespace quadsmc::apps
