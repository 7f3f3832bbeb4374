// One cost evaluation: a gains set run on every scenario of a set, in
// parallel with oneTBB, reduced in the scenarios' fixed order so that the
// result is bit-identical for any thread count.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "quadsmc/core/simulator.h"
#include "quadsmc/tuning/constraints.h"
#include "quadsmc/tuning/cost.h"


namespace quadsmc::tuning {

struct RunOutcome {
  double cost{0.0};
  CostTerms terms;
  bool diverged{false};
  double diverged_at_s{0.0};
  std::string divergence_reason;
  RunMetrics metrics;
};

struct Evaluation {
  double objective{0.0};                 ///< aggregated cost, without constraint penalties
  std::vector<double> constraints;       ///< g per configured limit (<= 0: holds)
  double violation{0.0};                 ///< sum max(0, g)
  double penalised{0.0};                 ///< objective + penalty_weight * violation
  int diverged_runs{0};
  std::array<double, kNumTerms> mean_terms{};  ///< over completed runs
  std::vector<RunOutcome> runs;          ///< in scenario order
  bool feasible() const { return violation <= 0.0; }
};

/// Spreads the scenario runs of each evaluation over processes (MPI ranks,
/// sweep/mpi_run_exchange.h). Every process forms the same list of tasks (single
/// runs and batches) and process `rank` of `size` runs the tasks t with
/// t % size == rank; AllGather then gives every process every result, so each
/// reduces the same vector in scenario order and follows the same search.
class RunExchange {
 public:
  virtual ~RunExchange() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Collective: on entry `results` holds this process's share (the entries i with
  /// owner[i] == rank()), on return all of them. `owner` is the same on every process.
  virtual void AllGather(std::vector<SimulationResult>* results, const std::vector<int>& owner) const = 0;
};

class Evaluator {
 public:
  /// Runs `reference` once on every scenario to fix the normalisation.
  /// @param threads 0: all cores (oneTBB default), else that many.
  /// @param exchange null: every run in this process; else shared with the other processes.
  /// @param arena null: an arena of `threads` of its own; else this one (shared by
  ///   evaluators whose Evaluate() calls run inside it, e.g. concurrent searches).
  Evaluator(std::vector<Scenario> scenarios, CostSettings cost, ConstraintSettings constraints,
            const ControllerGains& reference, int threads, const RunExchange* exchange = nullptr,
            std::shared_ptr<tbb::task_arena> arena = nullptr);
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  /// Safe to call from several threads at once (the runs of each call are isolated
  /// from the others' tasks); the result does not depend on what runs beside it.
  Evaluation Evaluate(const ControllerGains& gains) const;
  /// One run with its log (for plots).
  SimulationResult RunLogged(const ControllerGains& gains, int scenario_index) const;

  const std::vector<Scenario>& scenarios() const { return scenarios_; }
  const CostSettings& cost_settings() const { return cost_; }
  const ConstraintSettings& constraint_settings() const { return constraints_; }
  const std::vector<RawIndices>& reference_indices() const { return reference_; }
  int threads() const { return threads_; }

 private:
  std::vector<SimulationResult> RunAll(const ControllerGains& gains) const;

  const std::vector<Scenario> scenarios_;
  const CostSettings cost_;
  const ConstraintSettings constraints_;
  const int threads_;
  const RunExchange* const exchange_;
  const std::shared_ptr<tbb::task_arena> arena_;
  std::vector<RawIndices> reference_;
};

}  // namespace quadsmc::tuning
