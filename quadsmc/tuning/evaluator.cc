#include "quadsmc/tuning/evaluator.h"

#include <cmath>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace quadsmc::tuning {

Evaluator::Evaluator(std::vector<Scenario> scenarios, CostSettings cost, ConstraintSettings constraints,
                     const ControllerGains& reference, int threads, const RunExchange* exchange)
    : scenarios_(std::move(scenarios)),
      cost_(std::move(cost)),
      constraints_(std::move(constraints)),
      threads_(threads > 0 ? threads : tbb::this_task_arena::max_concurrency()),
      exchange_(exchange != nullptr && exchange->size() > 1 ? exchange : nullptr),
      arena_(std::make_unique<tbb::task_arena>(threads_)) {
  for (const ConstraintLimit& c : constraints_.limits) {
    if (!(c.limit > 0.0)) throw std::invalid_argument(ConstraintName(c.kind) + ": limit must be > 0");
  }
  for (const SimulationResult& r : RunAll(reference)) reference_.push_back(RawIndicesOf(r, cost_.tracking));
}

Evaluator::~Evaluator() = default;

std::vector<SimulationResult> Evaluator::RunAll(const ControllerGains& gains) const {
  std::vector<SimulationResult> results(scenarios_.size());
  // This process's share: every run, or every size-th one from its rank.
  const std::size_t first = exchange_ ? static_cast<std::size_t>(exchange_->rank()) : 0;
  const std::size_t stride = exchange_ ? static_cast<std::size_t>(exchange_->size()) : 1;
  const std::size_t mine = first < scenarios_.size() ? (scenarios_.size() - first + stride - 1) / stride : 0;
  arena_->execute([&] {
    // Grain 1: runs are long (milliseconds) and of unequal length.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mine, 1), [&](const auto& range) {
      for (std::size_t k = range.begin(); k != range.end(); ++k) {
        const std::size_t i = first + k * stride;
        Scenario s = scenarios_[i];
        s.gains = gains;
        results[i] = Simulate(s);
      }
    });
  });
  if (exchange_) exchange_->AllGather(&results);
  return results;
}

SimulationResult Evaluator::RunLogged(const ControllerGains& gains, int index) const {
  Scenario s = scenarios_.at(static_cast<std::size_t>(index));
  s.gains = gains;
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  return Simulate(s, o);
}

Evaluation Evaluator::Evaluate(const ControllerGains& gains) const {
  const std::vector<SimulationResult> results = RunAll(gains);
  Evaluation e;
  std::vector<double> costs;
  std::vector<double> divergence(results.size(), 0.0);
  int completed = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const SimulationResult& r = results[i];
    RunOutcome o;
    o.cost = RunCost(r, reference_[i], cost_, &o.terms);
    o.diverged = r.diverged;
    o.diverged_at_s = r.diverged_at_s;
    o.divergence_reason = r.divergence_reason;
    o.metrics = r.metrics;
    costs.push_back(o.cost);
    if (r.diverged) {
      ++e.diverged_runs;
      divergence[i] = 1.0 + (1.0 - std::clamp(r.diverged_at_s / std::max(r.planned_duration_s, 1e-9), 0.0, 1.0));
    } else {
      ++completed;
      for (int t = 0; t < kNumTerms; ++t) e.mean_terms[t] += o.terms.values[t];
    }
    e.runs.push_back(std::move(o));
  }
  if (completed > 0) {
    for (double& t : e.mean_terms) t /= completed;
  }
  e.objective = Aggregate(costs, cost_.aggregation, cost_.cvar_alpha);
  for (const ConstraintLimit& c : constraints_.limits) {
    std::vector<double> q;
    for (std::size_t i = 0; i < results.size(); ++i) {
      const double hover = scenarios_[i].vehicle.mass_kg * scenarios_[i].vehicle.gravity_mps2;
      q.push_back(ConstrainedQuantity(c.kind, results[i], hover));
    }
    const double g = ConstraintValue(c, q, divergence);
    e.constraints.push_back(g);
    e.violation += std::max(0.0, g);
  }
  e.penalised = e.objective + constraints_.penalty_weight * e.violation;
  return e;
}

}  // namespace quadsmc::tuning
