#include "quadsmc/tuning/tuner.h"

#include <chrono>
#include <filesystem>
#include <cmath>

#include "quadsmc/tuning/history.h"
#include "quadsmc/tuning/scenario_set.h"

namespace quadsmc::tuning {

PointValue ToPointValue(const Evaluation& e) { return PointValue{e.objective, e.constraints}; }

namespace {

struct SearchStats {
  int diverged_candidates{0};
  std::vector<int> diverged_per_scenario;
};

ControllerTuning TuneOne(const std::string& controller, const ControllerGains& start,
                         const std::vector<GainParameter>& params, const SearchSettings& search,
                         const Evaluator& train, const Evaluator* valid, const TuningRunOptions& opt,
                         std::uint64_t hash, const std::string& history_path, SearchStats* stats) {
  ControllerTuning t;
  t.controller = controller;
  t.space = std::make_unique<ParameterSpace>(start, params);
  t.start = start;
  const ParameterSpace& space = *t.space;
  stats->diverged_per_scenario.assign(train.scenarios().size(), 0);

  SearchProblem problem;
  problem.lower = space.lower();
  problem.upper = space.upper();
  problem.start = space.start();
  problem.num_constraints = static_cast<int>(train.constraint_settings().limits.size());
  problem.function = [&](const std::vector<double>& u) {
    const Evaluation e = train.Evaluate(space.ToGains(u));
    if (e.diverged_runs > 0) ++stats->diverged_candidates;
    for (std::size_t i = 0; i < e.runs.size(); ++i) stats->diverged_per_scenario[i] += e.runs[i].diverged ? 1 : 0;
    return ToPointValue(e);
  };
  EvaluationCache cache;
  std::unique_ptr<HistoryWriter> writer;
  SearchHooks hooks;
  hooks.stop = opt.stop;
  hooks.progress = opt.progress;
  if (!history_path.empty()) {
    const bool resume = opt.resume && std::filesystem::exists(history_path);
    if (resume) cache = ReadHistory(history_path, hash);
    writer = std::make_unique<HistoryWriter>(history_path, hash, resume);
    hooks.cache = &cache;
    hooks.record = [&](const HistoryEntry& e) { writer->Append(e); };
  }
  t.search = Search(problem, search, hooks);
  t.tuned = space.ToGains(t.search.best_u);
  t.train_start = train.Evaluate(start);
  t.train_tuned = train.Evaluate(t.tuned);
  if (valid) {
    t.valid_start = valid->Evaluate(start);
    t.valid_tuned = valid->Evaluate(t.tuned);
  }
  return t;
}

bool Beats(const Evaluation& tuned, const Evaluation& start) {
  // Feasibility first: no more violation than the start, then a lower penalised cost.
  return tuned.violation <= start.violation + 1e-12 && tuned.penalised < start.penalised;
}

}  // namespace

TuningOutcome RunTuning(const TuningConfig& config, const TuningRunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  TuningOutcome out;
  out.config = config;
  const int threads = opt.threads >= 0 ? opt.threads : config.threads;
  const std::vector<Scenario> train_set = BuildScenarioSet(config.training);
  for (const Scenario& s : train_set) out.training_names.push_back(s.name);
  Evaluator train(train_set, config.cost, config.constraints, config.reference, threads);
  out.threads = train.threads();
  std::unique_ptr<Evaluator> valid;
  if (!config.validation.trajectories.empty()) {
    const std::vector<Scenario> valid_set = BuildScenarioSet(config.validation);
    for (const Scenario& s : valid_set) out.validation_names.push_back(s.name);
    out.validation_scenarios = valid_set;
    valid = std::make_unique<Evaluator>(valid_set, config.cost, config.constraints, config.reference, threads);
    out.has_validation = true;
  }

  SearchStats stats;
  out.smc = TuneOne(std::holds_alternative<SmcGains>(config.start) ? "smc" : "pd", config.start, config.parameters,
                    config.search, train, valid.get(), opt, config.hash, opt.history_path, &stats);
  out.diverged_candidates = stats.diverged_candidates;
  out.diverged_per_scenario = stats.diverged_per_scenario;
  const bool interrupted = out.smc.search.interrupted;

  const Evaluation& s0 = out.has_validation ? *out.smc.valid_start : out.smc.train_start;
  const Evaluation& s1 = out.has_validation ? *out.smc.valid_tuned : out.smc.train_tuned;
  out.beats_start = Beats(s1, s0);
  if (out.has_validation) {
    // The limits `export` will check on the C controller, here on the C++ runs of the tuned gains.
    for (std::size_t i = 0; i < s1.runs.size(); ++i) {
      const RunOutcome& r = s1.runs[i];
      if (r.diverged) {
        out.limit_failures.push_back(out.validation_names[i] + ": diverged (" + r.divergence_reason + ")");
        continue;
      }
      for (const std::string& p : io::LimitProblems(r.metrics, config.validation_limits)) {
        out.limit_failures.push_back(out.validation_names[i] + ": " + p);
      }
    }
  }
  char buf[320];
  std::snprintf(buf, sizeof buf, ": tuned %.4g vs start %.4g (penalised cost; constraint violation %.3g vs %.3g)",
                s1.penalised, s0.penalised, s1.violation, s0.violation);
  out.verdict = std::string(out.beats_start ? "the tuned gains BEAT the start gains" : "the tuned gains do NOT beat the start gains") +
                (out.has_validation ? " on the held-out set" : " on the training set (no held-out set configured)") + buf;

  if (config.sensitivity && !interrupted) {
    const ParameterSpace& space = *out.smc.space;
    const std::vector<double> values = space.ToValues(out.smc.search.best_u);
    for (int i = 0; i < space.size(); ++i) {
      SensitivityRow row;
      row.label = space.parameters()[i].Label();
      row.value = values[i];
      for (int sign : {-1, 1}) {
        std::vector<double> v = values;
        v[i] *= 1.0 + sign * config.sensitivity_step;
        if (v[i] < space.parameters()[i].lower || v[i] > space.parameters()[i].upper) row.outside_bounds = true;
        ControllerGains g = space.ToGains(space.ToCoordinates(v));
        (sign < 0 ? row.cost_minus : row.cost_plus) = train.Evaluate(g).penalised;
      }
      out.sensitivity.push_back(row);
    }
  }
  if (config.pd.enabled && !interrupted) {
    SearchStats pd_stats;
    const std::string pd_history =
        opt.history_path.empty() ? "" : (std::filesystem::path(opt.history_path).parent_path() / "history_pd.txt").string();
    out.pd = TuneOne("pd", config.pd.start, config.pd.parameters, config.pd.search, train, valid.get(), opt,
                     config.hash ^ 0x9e3779b97f4a7c15ull, pd_history, &pd_stats);
  }
  // The tracking figure: the first held-out scenario, else the first training one.
  const Evaluator& shown = valid ? *valid : train;
  out.tracking_scenario = shown.scenarios().front().name;
  out.tracking_start = shown.RunLogged(out.smc.start, 0);
  out.tracking_tuned = shown.RunLogged(out.smc.tuned, 0);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace quadsmc::tuning
