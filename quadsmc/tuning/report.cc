#include "quadsmc/tuning/report.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/plots.h"
#include "quadsmc/io/scenario_writer.h"
#include "quadsmc/io/validation_limits.h"
#include "quadsmc/tuning/history.h"

#ifndef QUADSMC_VERSION
#define QUADSMC_VERSION "unknown"
#endif

namespace quadsmc::tuning {

namespace {

namespace fs = std::filesystem;

std::string F(double v, const char* fmt = "%.4g") {
  if (std::isnan(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

std::string ConstraintDisplay(const ConstraintLimit& c, double g) {
  // Back from g = value / limit - 1 to the value in the limit's units (deg for tilt).
  const double scale = c.kind == ConstraintKind::kMaxTilt ? 180.0 / M_PI : 1.0;
  return F((g + 1.0) * c.limit * scale);
}

double LimitDisplay(const ConstraintLimit& c) { return c.kind == ConstraintKind::kMaxTilt ? c.limit * 180.0 / M_PI : c.limit; }

bool AnyStageConstrained(const SearchResult& s) {
  for (const auto& st : s.stages) {
    if (st.constrained) return true;
  }
  return false;
}

void EmitEvaluation(YAML::Emitter& y, const Evaluation& e, const ConstraintSettings& cs) {
  y << YAML::BeginMap;
  y << YAML::Key << "objective" << YAML::Value << e.objective;
  y << YAML::Key << "penalised" << YAML::Value << e.penalised;
  y << YAML::Key << "violation" << YAML::Value << e.violation;
  y << YAML::Key << "diverged_runs" << YAML::Value << e.diverged_runs;
  y << YAML::Key << "mean_terms" << YAML::Value << YAML::BeginMap;
  for (int i = 0; i < kNumTerms; ++i) y << YAML::Key << TermNames()[i] << YAML::Value << e.mean_terms[i];
  y << YAML::EndMap;
  y << YAML::Key << "constraints" << YAML::Value << YAML::BeginMap;
  for (std::size_t j = 0; j < cs.limits.size(); ++j) y << YAML::Key << ConstraintName(cs.limits[j].kind) << YAML::Value << e.constraints[j];
  y << YAML::EndMap << YAML::EndMap;
}

// Every metric of one run as (name, value) rows, for the before/after tables.
std::vector<std::pair<std::string, double>> MetricRows(const RunOutcome& r) {
  const RunMetrics& m = r.metrics;
  std::vector<std::pair<std::string, double>> rows;
  const char* ax[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const ErrorIndices& e = m.position[i];
    rows.push_back({std::string("IAE ") + ax[i] + " [m s]", e.iae});
    rows.push_back({std::string("ISE ") + ax[i] + " [m2 s]", e.ise});
    rows.push_back({std::string("MAE ") + ax[i] + " [m]", e.mae});
    rows.push_back({std::string("RMS 2nd half ") + ax[i] + " [m]", e.rms_last_half});
    rows.push_back({std::string("overshoot ") + ax[i] + " [m]", e.overshoot});
    rows.push_back({std::string("settling ") + ax[i] + " [s]", e.settling_time_s});
  }
  for (int i = 0; i < 3; ++i) {
    rows.push_back({"IAE e_R" + std::to_string(i + 1), m.attitude[i].iae});
    rows.push_back({"ISE e_R" + std::to_string(i + 1), m.attitude[i].ise});
  }
  rows.push_back({"RMS 2nd half |e_R|", m.attitude_error_rms_last_half});
  rows.push_back({"max tilt [deg]", m.max_tilt_rad * 180.0 / M_PI});
  for (int i = 0; i < 4; ++i) {
    const std::string u = "u" + std::to_string(i + 1);
    rows.push_back({"ISCI " + u, m.inputs[i].isci});
    rows.push_back({"max |" + u + "|", m.inputs[i].max_abs});
    rows.push_back({"chattering " + u + " [1/s]", m.inputs[i].chattering});
  }
  rows.push_back({"motor saturation share", m.motor_saturation_share});
  rows.push_back({"cost", r.cost});
  return rows;
}

void ScenarioTables(std::ostringstream& md, const std::vector<std::string>& names, const Evaluation& a,
                    const Evaluation& b) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    const RunOutcome& ra = a.runs[i];
    const RunOutcome& rb = b.runs[i];
    md << "\n#### " << names[i] << "\n\n";
    if (ra.diverged || rb.diverged) {
      md << "Start: " << (ra.diverged ? "DIVERGED at " + F(ra.diverged_at_s) + " s (" + ra.divergence_reason + ")" : "completed")
         << "; tuned: " << (rb.diverged ? "DIVERGED at " + F(rb.diverged_at_s) + " s (" + rb.divergence_reason + ")" : "completed")
         << ". Metrics of a diverged run cover the time until divergence.\n\n";
    }
    md << "| metric | start | tuned |\n|---|---:|---:|\n";
    const auto rows_a = MetricRows(ra);
    const auto rows_b = MetricRows(rb);
    for (std::size_t k = 0; k < rows_a.size(); ++k) {
      md << "| " << rows_a[k].first << " | " << F(rows_a[k].second) << " | " << F(rows_b[k].second) << " |\n";
    }
  }
}

void SummaryTable(std::ostringstream& md, const std::string& title, const Evaluation& a, const Evaluation& b,
                  const ConstraintSettings& cs) {
  md << "\n### " << title << "\n\n| quantity | start | tuned |\n|---|---:|---:|\n";
  md << "| aggregated cost (objective) | " << F(a.objective) << " | " << F(b.objective) << " |\n";
  md << "| penalised cost | " << F(a.penalised) << " | " << F(b.penalised) << " |\n";
  md << "| constraint violation (sum of max(0, g)) | " << F(a.violation) << " | " << F(b.violation) << " |\n";
  md << "| diverged runs | " << a.diverged_runs << " | " << b.diverged_runs << " |\n";
  for (int i = 0; i < kNumTerms; ++i) {
    md << "| mean term: " << TermNames()[i] << " | " << F(a.mean_terms[i]) << " | " << F(b.mean_terms[i]) << " |\n";
  }
  for (std::size_t j = 0; j < cs.limits.size(); ++j) {
    md << "| worst " << ConstraintName(cs.limits[j].kind) << " (limit " << F(LimitDisplay(cs.limits[j])) << ") | "
       << ConstraintDisplay(cs.limits[j], a.constraints[j]) << " | " << ConstraintDisplay(cs.limits[j], b.constraints[j])
       << " |\n";
  }
}

std::string GainsLine(const ParameterSpace& space, const ControllerGains& g) {
  std::string s;
  const auto v = space.ValuesOf(g);
  for (int i = 0; i < space.size(); ++i) s += (i ? ", " : "") + space.parameters()[i].Label() + " = " + F(v[i]);
  return s;
}

std::string Upper(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return s;
}

// One line on the convergence check of a controller's returned gains.
std::string ConvergenceText(const TuningOutcome& o, const ControllerTuning& t) {
  const double tol = o.config.search.convergence_tolerance;
  const std::string step = F(100 * o.config.sensitivity_step) + " %";
  if (t.chosen < 0) return "not applicable: the start gains were returned";
  const SearchResult& s = t.search;
  if (s.interrupted) return "not checked: interrupted";
  if (!s.convergence_checked) return "not checked";
  if (s.converged) {
    return "yes: no coordinate step of " + step + " lowers the penalised training cost by more than " + F(100 * tol) +
           " % (after " + std::to_string(s.polish_rounds) + " polish round(s) from improving steps)";
  }
  std::string what = "no";
  if (s.improving_coordinate >= 0) {
    what += ": " + t.space->parameters()[static_cast<std::size_t>(s.improving_coordinate)].Label() + " at " +
            (s.improving_sign < 0 ? "-" : "+") + step + " lowered the penalised training cost by " +
            F(100 * s.improving_share, "%.3g") + " % (limit " + F(100 * tol) +
            " %); the returned gains include that step";
  }
  if (s.time_limited) what += " (a wall-clock limit fired)";
  return what;
}

// The files the result depends on beside the config, by hash: export checks
// that it is given the calibration the gains were tuned with.
void EmitInputFiles(YAML::Emitter& y, const TuningConfig& c) {
  y << YAML::Key << "vehicle" << YAML::Value << YAML::BeginMap << YAML::Key << "file" << YAML::Value
    << c.vehicle_input.file << YAML::Key << "sha256" << YAML::Value << c.vehicle_input.sha256 << YAML::EndMap;
  y << YAML::Key << "calibration" << YAML::Value;
  if (const auto& cal = c.calibration_input) {
    y << YAML::BeginMap << YAML::Key << "file" << YAML::Value << cal->file << YAML::Key << "sha256" << YAML::Value
      << cal->sha256 << YAML::Key << "estimated_state_trajectories" << YAML::Value << c.calibrated_trajectories
      << YAML::EndMap;
  } else {
    y << "none";
  }
}

// gains.yaml `provenance`: the tool, the inputs, the search and how the run went.
void EmitProvenance(YAML::Emitter& y, const TuningOutcome& o) {
  y << YAML::Key << "provenance" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "tool" << YAML::Value << "quadsmc tune";
  y << YAML::Key << "tool_version" << YAML::Value << QUADSMC_VERSION;
  y << YAML::Key << "config" << YAML::Value << o.config.source;
  y << YAML::Key << "config_hash" << YAML::Value << "fnv1a64:" + HashHex(o.config.hash);
  EmitInputFiles(y, o.config);
  y << YAML::Key << "seed" << YAML::Value << o.config.search.seed;
  y << YAML::Key << "start_gains" << YAML::Value << o.config.start_name;
  y << YAML::Key << "algorithm" << YAML::Value << YAML::BeginSeq;
  for (const auto& st : o.smc.search.stages) {
    y << YAML::BeginMap << YAML::Key << "name" << YAML::Value << st.algorithm << YAML::Key << "evaluations" << YAML::Value
      << st.evaluations << YAML::Key << "constraints" << YAML::Value << (st.constrained ? "nlopt" : "penalty")
      << YAML::Key << "stop" << YAML::Value << st.stop_reason << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "evaluations" << YAML::Value << o.smc.search.evaluations;
  y << YAML::Key << "searches" << YAML::Value << static_cast<int>(o.smc.runs.size());
  y << YAML::Key << "chosen_search_seed" << YAML::Value;
  if (o.smc.chosen >= 0) {
    y << o.smc.runs[static_cast<std::size_t>(o.smc.chosen)].seed;
  } else {
    y << "none (start gains returned)";
  }
  y << YAML::Key << "evaluations_all_searches" << YAML::Value << o.smc.evaluations;
  y << YAML::Key << "converged" << YAML::Value << (o.smc.converged ? "yes" : "no");
  y << YAML::Key << "convergence" << YAML::Value << ConvergenceText(o, o.smc);
  y << YAML::Key << "interrupted" << YAML::Value << o.smc.search.interrupted;
  // Thread count and wall time are how the run went, not what it found: the rest of
  // this file is the same for any machine, load and thread count.
  y << YAML::Key << "time_limited" << YAML::Value << o.time_limited;
  y << YAML::Key << "wall_time_s" << YAML::Value << o.wall_time_s;
  y << YAML::Key << "training_scenarios" << YAML::Value << YAML::Flow << o.training_names;
  y << YAML::EndMap;
}

// The held-out scenarios inline, so the file is self-contained; their gains
// are left out: export flies them with this file's gains.
void EmitHeldOutScenarios(YAML::Emitter& y, const TuningOutcome& o) {
  y << YAML::Key << "scenarios" << YAML::Value << YAML::BeginSeq;
  io::ScenarioWriteOptions wo;
  wo.gains = false;
  for (const Scenario& s : o.validation_scenarios) {
    y << YAML::BeginMap << YAML::Key << "name" << YAML::Value << s.name << YAML::Key << "scenario" << YAML::Value;
    io::EmitScenario(y, s, wo);
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
}

// gains.yaml `validation`: the verdict export checks, the limits, and the held-out runs.
void EmitValidation(YAML::Emitter& y, const TuningOutcome& o) {
  y << YAML::Key << "validation" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "beats_start" << YAML::Value << o.beats_start;
  // `verdict` is the machine-readable pass/fail that `export` checks (docs/export.md).
  y << YAML::Key << "verdict" << YAML::Value << (o.beats_start ? "pass" : "fail");
  y << YAML::Key << "verdict_text" << YAML::Value << o.verdict;
  y << YAML::Key << "held_out_scenarios" << YAML::Value << YAML::Flow << o.validation_names;
  // The limits export checks on every held-out scenario, and whether the tuned
  // gains' C++ runs meet them here.
  y << YAML::Key << "limits" << YAML::Value;
  io::EmitValidationLimits(y, o.config.validation_limits);
  if (o.has_validation) {
    y << YAML::Key << "limits_met" << YAML::Value << o.limit_failures.empty();
    if (!o.limit_failures.empty()) y << YAML::Key << "limit_failures" << YAML::Value << o.limit_failures;
    // The controller's nominal vehicle; the scenarios below carry their plants
    // (Monte-Carlo samples differ from it in drag and motor limits).
    y << YAML::Key << "vehicle" << YAML::Value;
    io::EmitVehicle(y, o.config.validation.vehicle);
    EmitHeldOutScenarios(y, o);
    y << YAML::Key << "start" << YAML::Value;
    EmitEvaluation(y, *o.smc.valid_start, o.config.constraints);
    y << YAML::Key << "tuned" << YAML::Value;
    EmitEvaluation(y, *o.smc.valid_tuned, o.config.constraints);
  }
  y << YAML::EndMap;
}

// gains.yaml `cost`: the cost's settings and the training costs before and after.
void EmitTrainingCost(YAML::Emitter& y, const TuningOutcome& o) {
  y << YAML::Key << "cost" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "aggregate" << YAML::Value << AggregationName(o.config.cost.aggregation);
  y << YAML::Key << "tracking" << YAML::Value << (o.config.cost.tracking == TrackingNorm::kIae ? "iae" : "ise");
  y << YAML::Key << "normalised_by" << YAML::Value << o.config.reference_name;
  y << YAML::Key << "training_start" << YAML::Value;
  EmitEvaluation(y, o.smc.train_start, o.config.constraints);
  y << YAML::Key << "training_tuned" << YAML::Value;
  EmitEvaluation(y, o.smc.train_tuned, o.config.constraints);
  y << YAML::EndMap;
}

nlohmann::json EvaluationJson(const Evaluation& e) {
  nlohmann::json x;
  x["objective"] = e.objective;
  x["penalised"] = e.penalised;
  x["violation"] = e.violation;
  x["diverged_runs"] = e.diverged_runs;
  for (int i = 0; i < kNumTerms; ++i) x["terms"][TermNames()[i]] = e.mean_terms[i];
  return x;
}

// One controller of the comparison: its costs on the comparison's set and every search.
nlohmann::json ControllerJson(const TuningOutcome& o, const ControllerTuning& t) {
  nlohmann::json x;
  x["controller"] = t.controller;
  x["start_gains"] = t.start_name;
  x["searches"] = t.runs.size();
  x["evaluations"] = t.evaluations;
  x["set"] = o.has_validation ? "held-out" : "training";
  x["best"] = t.best;
  x["median"] = t.median;
  x["worst"] = t.worst;
  x["start"] = o.has_validation ? t.valid_start->penalised : t.train_start.penalised;
  x["returned"] = t.chosen >= 0 ? "search" : "start";
  x["returned_cost"] = o.has_validation ? t.valid_tuned->penalised : t.train_tuned.penalised;
  x["converged"] = t.converged;
  for (const SearchRun& r : t.runs) {
    nlohmann::json k;
    k["seed"] = r.seed;
    k["evaluations"] = r.search.evaluations;
    k["converged"] = r.search.converged;
    k["training_penalised"] = r.train_tuned.penalised;
    if (r.valid_tuned) k["held_out_penalised"] = r.valid_tuned->penalised;
    k["worse_than_start"] = r.worse_than_start;
    if (r.worse_than_start) k["why"] = r.why;
    x["runs"].push_back(k);
  }
  return x;
}

// The comparison: every controller, every search, and the verdicts.
nlohmann::json ComparisonJson(const TuningOutcome& o) {
  nlohmann::json c;
  c["controllers"].push_back(ControllerJson(o, o.smc));
  for (const ControllerTuning& t : o.contenders) c["controllers"].push_back(ControllerJson(o, t));
  for (const ComparisonVerdict& v : o.comparison) {
    c["verdicts"].push_back({{"a", v.a},
                             {"b", v.b},
                             {"significant", v.significant},
                             {"winner", v.winner},
                             {"median_gap", v.median_gap},
                             {"text", v.text}});
  }
  return c;
}

}  // namespace

std::string GainsFileText(const TuningOutcome& o) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  io::EmitGains(y, o.smc.tuned);
  EmitProvenance(y, o);
  EmitValidation(y, o);
  EmitTrainingCost(y, o);
  y << YAML::EndMap;
  return "# Written by quadsmc tune; readable by `quadsmc simulate --gains` and `quadsmc export --gains`.\n" +
         std::string(y.c_str()) + "\n";
}

nlohmann::json SummaryJson(const TuningOutcome& o) {
  nlohmann::json j;
  j["config"] = o.config.source;
  j["config_hash"] = HashHex(o.config.hash);
  j["vehicle"] = {{"file", o.config.vehicle_input.file}, {"sha256", o.config.vehicle_input.sha256}};
  if (const auto& cal = o.config.calibration_input) {
    j["calibration"] = {{"file", cal->file},
                        {"sha256", cal->sha256},
                        {"estimated_state_trajectories", o.config.calibrated_trajectories}};
  } else {
    j["calibration"] = nullptr;
  }
  j["seed"] = o.config.search.seed;
  j["threads"] = o.threads;
  j["wall_time_s"] = o.wall_time_s;
  j["evaluations"] = o.smc.search.evaluations;
  j["interrupted"] = o.smc.search.interrupted;
  j["beats_start"] = o.beats_start;
  j["verdict"] = o.verdict;
  j["diverged_candidates"] = o.diverged_candidates;
  const auto& space = *o.smc.space;
  const auto values = space.ValuesOf(o.smc.tuned);
  for (int i = 0; i < space.size(); ++i) j["tuned"][space.parameters()[i].Label()] = values[i];
  j["training"]["start"] = EvaluationJson(o.smc.train_start);
  j["training"]["tuned"] = EvaluationJson(o.smc.train_tuned);
  if (o.has_validation) {
    j["validation"]["start"] = EvaluationJson(*o.smc.valid_start);
    j["validation"]["tuned"] = EvaluationJson(*o.smc.valid_tuned);
  }
  for (const auto& st : o.smc.search.stages) {
    j["stages"].push_back({{"algorithm", st.algorithm}, {"evaluations", st.evaluations}, {"constrained", st.constrained},
                           {"stop", st.stop_reason}, {"best_after", st.best_after}});
  }
  j["converged"] = o.smc.converged;
  j["convergence"] = ConvergenceText(o, o.smc);
  j["time_limited"] = o.time_limited;
  if (o.config.compare.enabled) j["comparison"] = ComparisonJson(o);
  return j;
}

namespace {

// Title, verdict and the export limits on the held-out runs.
void ReportHeading(std::ostringstream& md, const TuningOutcome& o) {
  const TuningConfig& c = o.config;
  md << "# Tuning report: " << c.name << "\n\n";
  md << "**Verdict: " << o.verdict << ".**\n\n";
  if (o.has_validation) {
    const io::ValidationLimits& l = c.validation_limits;
    md << "Export's limits (`validation.limits` in gains.yaml: late position RMS <= "
       << F(l.max_position_rms_last_half_m) << " m, late |e_R| RMS <= " << F(l.max_attitude_rms_last_half)
       << ", tilt <= " << F(l.max_tilt_rad * 180.0 / M_PI) << " deg) on the tuned gains' held-out runs: "
       << (o.limit_failures.empty() ? std::string("all met")
                                    : "NOT met (" + std::to_string(o.limit_failures.size()) + ")")
       << ". gains.yaml carries the " << o.validation_scenarios.size()
       << " held-out scenarios inline; `quadsmc export` flies them.\n";
    for (const auto& f : o.limit_failures) md << "- " << f << "\n";
    md << "\n";
  }
}

// Inputs, budget, convergence and divergences of the run.
void ReportRunFacts(std::ostringstream& md, const TuningOutcome& o) {
  const TuningConfig& c = o.config;
  const ControllerTuning& t = o.smc;
  md << "- config: `" << c.source << "` (FNV-1a 64 hash " << HashHex(c.hash) << "), seed " << c.search.seed << ", "
     << o.threads << " thread(s), quadsmc " << QUADSMC_VERSION << "\n";
  md << "- vehicle: `" << c.vehicle_input.file << "` (sha256 " << c.vehicle_input.sha256 << ")\n";
  if (c.calibration_input) {
    md << "- calibration: `" << c.calibration_input->file << "` (sha256 " << c.calibration_input->sha256
       << "), applied to the sensors of " << c.calibrated_trajectories << " estimated-state trajectory(ies)\n";
  }
  md << "- wall time " << F(o.wall_time_s, "%.1f") << " s (the returned search " << F(t.search.wall_time_s, "%.1f")
     << " s), " << t.search.evaluations << " evaluations of " << o.training_names.size()
     << " training scenarios in the "
     << "returned search, " << t.evaluations << " in its " << t.runs.size() << " search(es)"
     << (t.search.replayed ? " (" + std::to_string(t.search.replayed) + " replayed from the history file)" : "")
     << "\n";
  if (t.search.interrupted)
    md << "- **interrupted (Ctrl-C)**: these are the best gains found before the stop; sensitivity and the comparison "
          "were skipped\n";
  md << "- converged: **" << (t.converged ? "yes" : "no") << "** (" << ConvergenceText(o, t) << ")\n";
  if (o.time_limited) {
    md << "- **a wall-clock limit fired**: a stage stopped on time, not on its evaluation budget or tolerance, so "
          "these "
          "results depend on the machine's speed and load; raise or remove `max_time_s` for a reproducible result\n";
  }
  md << "- start gains `" << c.start_name << "`; cost terms normalised by `" << c.reference_name
     << "` on each scenario; "
     << "aggregation " << AggregationName(c.cost.aggregation)
     << (c.cost.aggregation == Aggregation::kCvar ? " at alpha " + F(c.cost.cvar_alpha) : "") << "\n";
  md << "- candidates with at least one diverged run during the search: " << o.diverged_candidates << " of "
     << t.search.evaluations - t.search.replayed << " evaluated";
  bool any = false;
  for (std::size_t i = 0; i < o.diverged_per_scenario.size(); ++i) {
    if (o.diverged_per_scenario[i] > 0) {
      md << (any ? ", " : " (") << o.training_names[i] << ": " << o.diverged_per_scenario[i];
      any = true;
    }
  }
  md << (any ? ")" : "") << "\n\n";
}

// The search stages.
void ReportSearch(std::ostringstream& md, const TuningOutcome& o) {
  const ControllerTuning& t = o.smc;
  md << "## Search\n\n| stage | algorithm | constraints | evaluations | stopped by | best penalised cost after "
        "|\n|---|---|---|---:|---|---:|\n";
  for (std::size_t k = 0; k < t.search.stages.size(); ++k) {
    const auto& st = t.search.stages[k];
    md << "| " << k + 1 << " | " << st.algorithm << " | "
       << (st.constrained ? "NLopt inequality constraints" : "penalty") << " | " << st.evaluations << " | "
       << st.stop_reason << " | " << F(st.best_after) << " |\n";
  }
  md << "\n![convergence](convergence.png)\n\n";
}

// The tuned parameters against their bounds and start values.
void ReportGains(std::ostringstream& md, const TuningOutcome& o) {
  const ControllerTuning& t = o.smc;
  md << "## Gains\n\n| parameter | lower | upper | start | tuned | at a bound |\n|---|---:|---:|---:|---:|---|\n";
  const auto& space = *t.space;
  const auto start_v = space.ValuesOf(t.start);
  const auto tuned_v = space.ValuesOf(t.tuned);
  for (int i = 0; i < space.size(); ++i) {
    const auto& p = space.parameters()[i];
    const bool at_bound =
        std::fabs(std::log(tuned_v[i] / p.lower)) < 1e-3 || std::fabs(std::log(tuned_v[i] / p.upper)) < 1e-3;
    md << "| " << p.Label() << (p.log_scale ? "" : " (linear)") << " | " << F(p.lower) << " | " << F(p.upper) << " | "
       << F(start_v[i]) << " | " << F(tuned_v[i]) << " | " << (at_bound ? "yes" : "") << " |\n";
  }
  if (space.start_was_clamped()) md << "\nA start value lay outside its bounds and was clamped for the search.\n";
  md << "\nAll other gains are frozen at the start values.\n";
}

// Each constraint at the start and at the optimum.
void ReportConstraints(std::ostringstream& md, const TuningOutcome& o) {
  const TuningConfig& c = o.config;
  const ControllerTuning& t = o.smc;
  md << "\n## Constraints\n\nEach constraint is g = worst value over the scenarios / limit - 1 <= 0; a diverged run "
        "counts as g = 1 + (1 - t_div/T). "
     << "Handled as "
     << (AnyStageConstrained(t.search) ? "NLopt inequality constraints in the stages marked so, penalties (weight "
                                       : "penalties (weight ")
     << F(c.constraints.penalty_weight)
     << " per unit of g) elsewhere. A constraint is *active* at the optimum when |g| < 0.02 "
     << "(binding within 2 % of its limit) or violated.\n\n";
  md << "| constraint | limit | start (training) | tuned (training) | active at the optimum "
        "|\n|---|---:|---:|---:|---|\n";
  for (std::size_t j = 0; j < c.constraints.limits.size(); ++j) {
    const auto& lim = c.constraints.limits[j];
    const double g = t.train_tuned.constraints[j];
    md << "| " << ConstraintName(lim.kind) << " | " << F(LimitDisplay(lim)) << " | "
       << ConstraintDisplay(lim, t.train_start.constraints[j]) << " | " << ConstraintDisplay(lim, g) << " | "
       << (g > 0.0     ? "VIOLATED"
           : g > -0.02 ? "active (binding)"
                       : "inactive")
       << " |\n";
  }
  if (c.constraints.limits.empty()) md << "| (none configured) | | | | |\n";
}

// The cost weights and the training / held-out summaries.
void ReportCost(std::ostringstream& md, const TuningOutcome& o) {
  const TuningConfig& c = o.config;
  const ControllerTuning& t = o.smc;
  md << "\n## Cost\n\nPer run: cost = sum of weight x term (docs/tuning.md); weights:";
  const auto w = c.cost.weights.AsArray();
  for (int i = 0; i < kNumTerms; ++i) md << " " << TermNames()[i] << " " << F(w[i]) << (i + 1 < kNumTerms ? "," : ".");
  md << "\n";
  SummaryTable(md, "Training set", t.train_start, t.train_tuned, c.constraints);
  if (o.has_validation) SummaryTable(md, "Held-out validation set", *t.valid_start, *t.valid_tuned, c.constraints);
}

// The tracking figure.
void ReportTracking(std::ostringstream& md, const TuningOutcome& o) {
  md << "\n## Tracking before and after\n\nScenario `" << o.tracking_scenario
     << "` (the first held-out scenario), start vs tuned gains.\n\n![tracking](tracking.png)\n";
}

// Cost change when one gain moves around the optimum.
void ReportSensitivity(std::ostringstream& md, const TuningOutcome& o) {
  const TuningConfig& c = o.config;
  const ControllerTuning& t = o.smc;
  if (!o.sensitivity.empty()) {
    md << "\n## Sensitivity around the optimum\n\nPenalised training cost when one gain moves by -/+ "
       << F(100 * c.sensitivity_step) << " % (the others at the optimum; optimum cost " << F(t.train_tuned.penalised)
       << ").\n\n";
    md << "| parameter | value | cost at -" << F(100 * c.sensitivity_step) << " % | cost at +"
       << F(100 * c.sensitivity_step) << " % | relative change (max) |\n|---|---:|---:|---:|---:|\n";
    for (const auto& r : o.sensitivity) {
      const double base = t.train_tuned.penalised;
      const double rel =
          std::max(std::fabs(r.cost_minus - base), std::fabs(r.cost_plus - base)) / std::max(base, 1e-12);
      md << "| " << r.label << (r.outside_bounds ? " (beyond a bound)" : "") << " | " << F(r.value) << " | "
         << F(r.cost_minus) << " | " << F(r.cost_plus) << " | " << F(100 * rel, "%.2f") << " % |\n";
    }
  }
}

// The controllers tuned by the same machinery, and the verdicts.
void ReportComparison(std::ostringstream& md, const TuningOutcome& o) {
  const TuningConfig& c = o.config;
  const ControllerTuning& t = o.smc;
  md << "\n## The comparison\n\n";
  if (c.compare.enabled) {
    const std::string set = o.has_validation ? "held-out" : "training";
    md << "Every controller tuned with the same cost, constraints, scenarios and search settings (the same evaluation "
          "budget per search), by "
       << c.compare.searches << " independent searches each (seeds " << c.search.seed << " to "
       << c.search.seed + static_cast<std::uint64_t>(c.compare.searches) - 1 << "). Costs are penalised " << set
       << " costs. A verdict needs every search of one controller to end below every search of the other.\n\n";
    for (const ComparisonVerdict& v : o.comparison) md << "- **" << v.text << "**\n";
    md << "\n| controller | start | best | median | worst | returned | evaluations | converged |\n"
          "|---|---:|---:|---:|---:|---:|---:|---|\n";
    std::vector<const ControllerTuning*> all{&t};
    for (const ControllerTuning& k : o.contenders) all.push_back(&k);
    for (const ControllerTuning* k : all) {
      const double start = o.has_validation ? k->valid_start->penalised : k->train_start.penalised;
      const double ret = o.has_validation ? k->valid_tuned->penalised : k->train_tuned.penalised;
      md << "| " << Upper(k->controller) << " (`" << k->start_name << "`) | " << F(start) << " | " << F(k->best)
         << " | " << F(k->median) << " | " << F(k->worst) << " | " << F(ret) << (k->chosen < 0 ? " (start)" : "")
         << " | " << k->evaluations << " | " << (k->converged ? "yes" : "no") << " |\n";
    }
    md << "\nPer search (" << set
       << " cost of each search's own result; the returned gains are the lowest training "
          "cost among the searches not worse than the start on the held-out set):\n\n"
          "| controller | seed | training | "
       << set
       << " | evaluations | converged | note |\n"
          "|---|---:|---:|---:|---:|---|---|\n";
    for (const ControllerTuning* k : all) {
      for (std::size_t r = 0; r < k->runs.size(); ++r) {
        const SearchRun& run = k->runs[r];
        md << "| " << Upper(k->controller) << " | " << run.seed << " | " << F(run.train_tuned.penalised) << " | "
           << F(run.valid_tuned ? run.valid_tuned->penalised : run.train_tuned.penalised) << " | "
           << run.search.evaluations << " | " << (run.search.converged ? "yes" : "no") << " | "
           << (run.worse_than_start               ? "WORSE than the start on the held-out set: " + run.why
               : static_cast<int>(r) == k->chosen ? "returned"
                                                  : "")
           << " |\n";
      }
    }
    for (const ControllerTuning* k : all) {
      if (k->chosen < 0 && !k->runs.empty()) {
        md << "\nEvery " << Upper(k->controller) << " search scored worse than its start on the held-out set, so its "
           << "start gains `" << k->start_name << "` are returned: a tuned set that is worse where it was not trained "
           << "is not worth having.\n";
      }
    }
    for (const ControllerTuning& k : o.contenders) {
      md << "\n" << Upper(k.controller) << " returned gains: " << GainsLine(*k.space, k.tuned) << "\n";
    }
  } else {
    md << "Not run: enable `compare` in the config to tune other controllers with the same machinery "
          "(docs/tuning.md).\n";
  }
}

// Every metric per scenario, start vs tuned, and the plot note.
void ReportMetrics(std::ostringstream& md, const TuningOutcome& o, const std::string& plot_note) {
  const ControllerTuning& t = o.smc;
  md << "\n## Every metric, start vs tuned\n\n### Training scenarios\n";
  ScenarioTables(md, o.training_names, t.train_start, t.train_tuned);
  if (o.has_validation) {
    md << "\n### Held-out validation scenarios\n";
    ScenarioTables(md, o.validation_names, *t.valid_start, *t.valid_tuned);
  }
  if (!plot_note.empty()) md << "\nNote: " << plot_note << "\n";
}

}  // namespace

std::string ReportMarkdown(const TuningOutcome& o, const std::string& plot_note) {
  std::ostringstream md;
  ReportHeading(md, o);
  ReportRunFacts(md, o);
  ReportSearch(md, o);
  ReportGains(md, o);
  ReportConstraints(md, o);
  ReportCost(md, o);
  ReportTracking(md, o);
  ReportSensitivity(md, o);
  ReportComparison(md, o);
  ReportMetrics(md, o, plot_note);
  return md.str();
}

std::string WriteTuningOutputs(const TuningOutcome& o, const std::string& dir) {
  const fs::path d(dir);
  std::ostringstream conv;
  conv << "evaluation,cost,best\n";
  const auto& s = o.smc.search;
  for (std::size_t i = 0; i < s.trace.size(); ++i) conv << i + 1 << "," << s.trace[i] << "," << s.best_trace[i] << "\n";
  io::WriteFileAtomic((d / "convergence.csv").string(), conv.str());
  std::ostringstream tr;
  tr << "t,ep_start,ep_tuned,eR_start,eR_tuned\n";
  const auto& a = o.tracking_start.log;
  const auto& b = o.tracking_tuned.log;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    tr << a[i].t_s << "," << a[i].e_p_W.norm() << "," << b[i].e_p_W.norm() << "," << a[i].e_R_B.norm() << ","
       << b[i].e_R_B.norm() << "\n";
  }
  io::WriteFileAtomic((d / "tracking.csv").string(), tr.str());
  std::string note;
  if (o.config.plots) {
    const std::string gp = R"(set datafile separator ','
set terminal pngcairo size 1100,700 font ',10' noenhanced
set grid
set output 'convergence.png'
set title 'Convergence: penalised training cost'
set xlabel 'evaluation'; set ylabel 'cost'; set logscale y
plot 'convergence.csv' using 1:2 with points pt 7 ps 0.3 title 'evaluated', '' using 1:3 with lines lw 2 title 'best so far (feasibility first)'
unset logscale y
unset title
set output 'tracking.png'
set multiplot layout 2,1 title 'Tracking on )" +
                           o.tracking_scenario + R"(: start vs tuned gains'
set xlabel ''; set ylabel '|e_p| [m]'; set logscale y
plot 'tracking.csv' using 1:2 with lines title 'start', '' using 1:3 with lines lw 2 title 'tuned'
set xlabel 't [s]'; set ylabel '|e_R|'
plot 'tracking.csv' using 1:4 with lines title 'start', '' using 1:5 with lines lw 2 title 'tuned'
unset multiplot
)";
    note = io::RunGnuplot(dir, "tuning_plots.gp", gp);
  } else {
    note = "figures disabled in the config (report.plots: false)";
  }
  io::WriteFileAtomic((d / "gains.yaml").string(), GainsFileText(o));
  io::WriteFileAtomic((d / "summary.json").string(), SummaryJson(o).dump(2) + "\n");
  io::WriteFileAtomic((d / "report.md").string(), ReportMarkdown(o, note));
  return note;
}

}  // namespace quadsmc::tuning
