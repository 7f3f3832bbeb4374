// What `quadsmc tune` writes: gains.yaml (readable by simulate and export),
// report.md, summary.json, the convergence and tracking data and figures.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "quadsmc/tuning/tuner.h"

namespace quadsmc::tuning {

/// gains.yaml with provenance, validation verdict and cost breakdown.
std::string GainsFileText(const TuningOutcome& o);
/// Machine-readable summary (also what `--json` prints).
nlohmann::json SummaryJson(const TuningOutcome& o);
/// The markdown report; `plot_note` explains missing figures ("" if drawn).
std::string ReportMarkdown(const TuningOutcome& o, const std::string& plot_note);
/// Writes every output into out_dir; returns "" or why figures are missing.
std::string WriteTuningOutputs(const TuningOutcome& o, const std::string& out_dir);

}  // namespace quadsmc::tuning
