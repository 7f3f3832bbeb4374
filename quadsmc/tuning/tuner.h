// The whole tuning job: search on the training set, then validation on the
// held-out set, sensitivity around the optimum and the optional PD+PD
// comparison. Pure computation: files are written by report.h.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/tuning/evaluator.h"
#include "quadsmc/tuning/parameter_space.h"
#include "quadsmc/tuning/search.h"
#include "quadsmc/tuning/tuning_config.h"

namespace quadsmc::tuning {

struct TuningRunOptions {
  int threads{-1};                         ///< >= 0 overrides the config (0: all cores)
  const std::atomic<bool>* stop{nullptr};  ///< set by Ctrl-C: stop and keep the best so far
  std::function<void(int, double, double)> progress;
  std::string history_path;                ///< "" : no history file
  bool resume{false};                      ///< replay history_path if it exists
  /// Non-null: the scenario runs of each evaluation are spread over processes
  /// (every process calls RunTuning with the same config; one writes the outputs).
  const RunExchange* exchange{nullptr};
};

struct SensitivityRow {
  std::string label;
  double value{0.0};
  double cost_minus{0.0}, cost_plus{0.0};  ///< penalised training cost at value (1 -+ step)
  bool outside_bounds{false};
};

/// One independent search of a controller and its result on both sets.
struct SearchRun {
  std::uint64_t seed{0};
  SearchResult search;
  ControllerGains tuned;
  Evaluation train_tuned;
  std::optional<Evaluation> valid_tuned;
  /// Held-out penalised cost above the start's: the search fitted the training set only.
  bool worse_than_start{false};
  std::string why;  ///< worse_than_start: the held-out scenarios where it lost most
};

/// Start and tuned gains of one controller on the training and held-out sets.
/// The returned gains (`tuned`) are those of the search with the lowest training
/// cost (feasibility first) among the searches that are not worse than the start
/// on the held-out set; the start gains when every search is.
struct ControllerTuning {
  std::string controller;
  std::string start_name;
  std::unique_ptr<ParameterSpace> space;
  std::vector<SearchRun> runs;
  int chosen{-1};       ///< index into runs; -1: the start gains were returned
  SearchResult search;  ///< of the chosen run (else of the first)
  ControllerGains start, tuned;
  Evaluation train_start, train_tuned;
  std::optional<Evaluation> valid_start, valid_tuned;
  bool converged{false};     ///< the chosen run passed the convergence check
  bool time_limited{false};  ///< a wall-clock limit fired in any of its searches
  int evaluations{0};        ///< over all its searches
  /// Held-out (else training) penalised cost of each search's result: best, median, worst.
  double best{0.0}, median{0.0}, worst{0.0};
};

/// The main controller against one contender, across their searches.
struct ComparisonVerdict {
  std::string a, b;         ///< controller kinds; a is the main one
  bool significant{false};  ///< the ranges of the searches do not overlap
  std::string winner;       ///< "" when not significant
  double median_gap{0.0};   ///< median(b) - median(a), penalised cost
  std::string text;
};

struct TuningOutcome {
  TuningConfig config;
  std::vector<std::string> training_names, validation_names;
  /// The held-out scenarios as flown (gains left default): gains.yaml carries
  /// them inline so that `export` flies exactly these.
  std::vector<Scenario> validation_scenarios;
  /// config.validation_limits broken by the tuned gains' held-out runs
  /// ("scenario: problem"); empty when all hold (or without a held-out set).
  std::vector<std::string> limit_failures;
  ControllerTuning smc;  ///< the main tuning (whatever its controller)
  std::vector<ControllerTuning> contenders;   ///< the comparison's other controllers
  std::vector<ComparisonVerdict> comparison;  ///< main vs each contender
  bool time_limited{false};                   ///< some wall-clock limit fired: results depend on machine load
  bool has_validation{false};
  bool beats_start{false};  ///< on the held-out set (training if none)
  std::string verdict;
  std::vector<SensitivityRow> sensitivity;
  std::string tracking_scenario;
  SimulationResult tracking_start, tracking_tuned;
  int threads{0};
  int diverged_candidates{0};  ///< evaluations of the search with at least one diverged run
  std::vector<int> diverged_per_scenario;
  double wall_time_s{0.0};
};

TuningOutcome RunTuning(const TuningConfig& config, const TuningRunOptions& options);

/// A PointValue from an Evaluation: objective and constraints g.
PointValue ToPointValue(const Evaluation& e);

}  // namespace quadsmc::tuning
