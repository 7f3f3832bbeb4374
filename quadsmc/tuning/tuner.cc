#include "quadsmc/tuning/tuner.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/tuning/history.h"
#include "quadsmc/tuning/scenario_set.h"

namespace quadsmc::tuning {

PointValue ToPointValue(const Evaluation& e) { return PointValue{e.objective, e.constraints}; }

namespace {

struct SearchStats {
  int diverged_candidates{0};
  std::vector<int> diverged_per_scenario;
};

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// Feasibility first, then penalised cost: the order of the search's best point.
bool TrainingBetter(const Evaluation& a, const Evaluation& b) {
  if (a.violation != b.violation) return a.violation < b.violation;
  return a.penalised < b.penalised;
}

// Why a tuned set lost to the start on the held-out set: the scenarios where it lost most.
std::string WhyWorse(const Evaluation& tuned, const Evaluation& start, const std::vector<std::string>& names) {
  std::vector<std::pair<double, std::size_t>> loss;
  for (std::size_t i = 0; i < tuned.runs.size(); ++i) loss.push_back({tuned.runs[i].cost - start.runs[i].cost, i});
  std::sort(loss.begin(), loss.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  std::string s = "it fits the training set but loses on held-out";
  for (std::size_t k = 0; k < std::min<std::size_t>(2, loss.size()) && loss[k].first > 0.0; ++k) {
    const std::size_t i = loss[k].second;
    s += (k ? ", " : " ") + names[i] + " (run cost " + Fmt(tuned.runs[i].cost) + " vs " + Fmt(start.runs[i].cost) +
         (tuned.runs[i].diverged ? ", diverged" : "") + ")";
  }
  if (tuned.violation > start.violation) {
    s += "; constraint violation " + Fmt(tuned.violation) + " vs " + Fmt(start.violation);
  }
  return s;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct ControllerJob {
  std::string controller, start_name;
  ControllerGains start;
  std::vector<GainParameter> parameters;
  std::uint64_t hash{0};
  std::string history_path;
};

// One controller's tuning, prepared before its searches run: the parameter
// space, the start's evaluations and the history. Every search of it runs on its
// own problem and cache (SearchOf), so that searches may run at the same time.
struct ControllerSetup {
  const ControllerJob* job{nullptr};
  ControllerTuning tuning;  ///< space, start and the start's evaluations so far
  /// The points of a resumed history; each search starts its own cache from them.
  EvaluationCache resumed;
  std::unique_ptr<HistoryWriter> writer;
  std::mutex writer_mutex;
};

// What one search of a controller leaves: its run and its divergence counts.
struct SearchOutput {
  std::optional<SearchRun> run;  ///< empty: it was stopped before its first point
  SearchStats stats;
};

void PrepareController(const ControllerJob& job, const Evaluator& train, const Evaluator* valid,
                       const TuningRunOptions& opt, ControllerSetup* setup) {
  setup->job = &job;
  ControllerTuning& t = setup->tuning;
  t.controller = job.controller;
  t.start_name = job.start_name;
  t.space = std::make_unique<ParameterSpace>(job.start, job.parameters);
  t.start = job.start;
  if (!job.history_path.empty()) {
    const bool resume = opt.resume && io::PathExists(job.history_path);
    if (resume) setup->resumed = ReadHistory(job.history_path, job.hash);
    setup->writer = std::make_unique<HistoryWriter>(job.history_path, job.hash, resume);
  }
  t.train_start = train.Evaluate(job.start);
  if (valid) t.valid_start = valid->Evaluate(job.start);
}

// Search k of a controller (seed config.search.seed + k), then its result on both
// sets. A function of the setup and k only: what runs beside it does not matter.
SearchOutput SearchOf(ControllerSetup& setup, int k, const TuningConfig& config, const Evaluator& train,
                      const Evaluator* valid, const std::vector<std::string>& valid_names, const TuningRunOptions& opt,
                      const std::function<void(int, double, double)>& progress) {
  SearchOutput out;
  if (opt.stop && opt.stop->load()) return out;
  const ParameterSpace& space = *setup.tuning.space;
  SearchStats& stats = out.stats;
  stats.diverged_per_scenario.assign(train.scenarios().size(), 0);

  SearchProblem problem;
  problem.lower = space.lower();
  problem.upper = space.upper();
  problem.start = space.start();
  problem.num_constraints = static_cast<int>(train.constraint_settings().limits.size());
  problem.function = [&](const std::vector<double>& u) {
    const Evaluation e = train.Evaluate(space.ToGains(u));
    if (e.diverged_runs > 0) ++stats.diverged_candidates;
    for (std::size_t i = 0; i < e.runs.size(); ++i) stats.diverged_per_scenario[i] += e.runs[i].diverged ? 1 : 0;
    return ToPointValue(e);
  };
  // The convergence check steps each gain by the report's sensitivity step, inside the box only.
  const double step = config.sensitivity_step;
  problem.neighbour = [&space, step](const std::vector<double>& u, int i,
                                     int sign) -> std::optional<std::vector<double>> {
    const double v = space.ToValue(i, u[i]) * (1.0 + sign * step);
    const GainParameter& p = space.parameters()[i];
    if (v < p.lower || v > p.upper) return std::nullopt;
    std::vector<double> w = u;
    w[i] = space.ToCoordinate(i, v);
    return w;
  };

  // A cache of this search's own points (and of a resumed history): the cost is a
  // function of the point alone, so a point met again is not re-simulated. Each
  // search has its own, so that what it replays does not depend on the others.
  EvaluationCache cache = setup.resumed;
  SearchHooks hooks;
  hooks.stop = opt.stop;
  hooks.progress = progress;
  hooks.cache = &cache;
  hooks.record = [&](const HistoryEntry& e) {
    cache.emplace(e.u, e.value);
    if (setup.writer) {
      const std::lock_guard<std::mutex> lock(setup.writer_mutex);
      setup.writer->Append(e);
    }
  };

  SearchRun run;
  SearchSettings s = config.search;
  s.seed = config.search.seed + static_cast<std::uint64_t>(k);
  run.seed = s.seed;
  run.search = Search(problem, s, hooks);
  if (run.search.best_u.empty()) return out;  // stopped before its first point
  run.tuned = space.ToGains(run.search.best_u);
  run.train_tuned = train.Evaluate(run.tuned);
  if (valid) {
    const ControllerTuning& t = setup.tuning;
    run.valid_tuned = valid->Evaluate(run.tuned);
    run.worse_than_start = run.valid_tuned->penalised > t.valid_start->penalised;
    if (run.worse_than_start) run.why = WhyWorse(*run.valid_tuned, *t.valid_start, valid_names);
  }
  out.run = std::move(run);
  return out;
}

// The controller's result from its searches, in seed order.
ControllerTuning FinishController(ControllerSetup& setup, std::vector<SearchOutput>& searches, SearchStats* stats) {
  ControllerTuning t = std::move(setup.tuning);
  stats->diverged_candidates = 0;
  stats->diverged_per_scenario.clear();
  // Stopped (Ctrl-C): some search did not run or did not finish, so the result is partial.
  bool stopped = false;
  for (SearchOutput& o : searches) {
    stopped = stopped || !o.run || o.run->search.interrupted;
    if (!o.run) continue;
    stats->diverged_candidates += o.stats.diverged_candidates;
    stats->diverged_per_scenario.resize(o.stats.diverged_per_scenario.size(), 0);
    for (std::size_t i = 0; i < o.stats.diverged_per_scenario.size(); ++i) {
      stats->diverged_per_scenario[i] += o.stats.diverged_per_scenario[i];
    }
    t.evaluations += o.run->search.evaluations;
    t.time_limited = t.time_limited || o.run->search.time_limited;
    t.runs.push_back(std::move(*o.run));
  }
  for (std::size_t k = 0; k < t.runs.size(); ++k) {
    const SearchRun& r = t.runs[k];
    if (r.worse_than_start) continue;
    if (t.chosen < 0 || TrainingBetter(r.train_tuned, t.runs[static_cast<std::size_t>(t.chosen)].train_tuned)) {
      t.chosen = static_cast<int>(k);
    }
  }
  if (!t.runs.empty()) t.search = t.runs[static_cast<std::size_t>(std::max(t.chosen, 0))].search;
  t.search.interrupted = t.search.interrupted || stopped;
  if (t.chosen >= 0) {
    const SearchRun& r = t.runs[static_cast<std::size_t>(t.chosen)];
    t.tuned = r.tuned;
    t.train_tuned = r.train_tuned;
    t.valid_tuned = r.valid_tuned;
    t.converged = r.search.converged;
  } else {
    t.tuned = t.start;
    t.train_tuned = t.train_start;
    t.valid_tuned = t.valid_start;
  }
  std::vector<double> scores;
  for (const SearchRun& r : t.runs)
    scores.push_back(r.valid_tuned ? r.valid_tuned->penalised : r.train_tuned.penalised);
  if (!scores.empty()) {
    t.best = *std::min_element(scores.begin(), scores.end());
    t.worst = *std::max_element(scores.begin(), scores.end());
    t.median = Median(scores);
  }
  return t;
}

bool Beats(const Evaluation& tuned, const Evaluation& start) {
  // Feasibility first: no more violation than the start, then a lower penalised cost.
  return tuned.violation <= start.violation + 1e-12 && tuned.penalised < start.penalised;
}

// "Beyond the spread": every search of one controller ends below every search of the other.
ComparisonVerdict Compare(const ControllerTuning& a, const ControllerTuning& b, bool held_out) {
  ComparisonVerdict v;
  v.a = a.controller;
  v.b = b.controller;
  v.median_gap = b.median - a.median;
  const std::string set = held_out ? "held-out" : "training";
  auto upper = [](std::string s) {
    for (char& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    return s;
  };
  const std::string A = upper(a.controller), B = upper(b.controller);
  const std::string counts = " over " + std::to_string(a.runs.size()) + " and " + std::to_string(b.runs.size()) +
                             " searches; " + set + " penalised cost, median " + Fmt(a.median) + " vs " + Fmt(b.median) +
                             ")";
  if (a.worst < b.best) {
    v.significant = true;
    v.winner = a.controller;
    v.text = A + " better than " + B + " by " + Fmt(b.median - a.median) + ", beyond the spread (" + A + " worst " +
             Fmt(a.worst) + " < " + B + " best " + Fmt(b.best) + counts;
  } else if (b.worst < a.best) {
    v.significant = true;
    v.winner = b.controller;
    v.text = B + " better than " + A + " by " + Fmt(a.median - b.median) + ", beyond the spread (" + B + " worst " +
             Fmt(b.worst) + " < " + A + " best " + Fmt(a.best) + counts;
  } else {
    v.text = "no significant difference between " + A + " and " + B + " (their ranges [" + Fmt(a.best) + ", " +
             Fmt(a.worst) + "] and [" + Fmt(b.best) + ", " + Fmt(b.worst) + "] overlap" + counts;
  }
  return v;
}

std::string HistoryPath(const std::string& main_path, const std::string& controller) {
  if (main_path.empty()) return "";
  return (std::filesystem::path(main_path).parent_path() / ("history_" + controller + ".txt")).string();
}

}  // namespace

namespace {

// The controllers to tune: the main one, then the comparison's contenders.
std::vector<ControllerJob> ControllerJobs(const TuningConfig& config, const TuningRunOptions& opt) {
  std::vector<ControllerJob> jobs{ControllerJob{io::ControllerName(config.start), config.start_name, config.start,
                                                config.parameters, config.hash, opt.history_path}};
  if (config.compare.enabled) {
    for (const ContenderConfig& k : config.compare.contenders) {
      jobs.push_back(ControllerJob{k.controller, k.start_name, k.start, k.parameters,
                                   config.hash ^ Fnv1a64(k.controller), HistoryPath(opt.history_path, k.controller)});
    }
  }
  return jobs;
}

// Every search of every controller: outputs[c][k] is search k of controller c.
std::vector<std::vector<SearchOutput>> RunSearches(const std::vector<std::unique_ptr<ControllerSetup>>& setups,
                                                   const TuningConfig& config, const Evaluator& train,
                                                   const Evaluator* valid,
                                                   const std::vector<std::string>& validation_names,
                                                   const TuningRunOptions& opt, tbb::task_arena& arena) {
  // Every search of every controller is independent of the others (its own seed,
  // problem and cache), so they run at the same time, and each gives the same
  // result whatever runs beside it, on any number of threads. Under MPI every
  // evaluation is a collective exchange, which all processes must call in the same
  // order: there the searches run one after the other.
  const int searches = config.Searches();
  std::vector<std::vector<SearchOutput>> outputs(setups.size(), std::vector<SearchOutput>(searches));
  std::mutex progress_mutex;
  int progress_evaluations = 0;
  double progress_best = std::numeric_limits<double>::infinity();
  const auto progress_of = [&](std::size_t c) -> std::function<void(int, double, double)> {
    if (!opt.progress) return {};
    return [&, c](int, double best, double elapsed) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      ++progress_evaluations;
      if (c == 0) progress_best = std::min(progress_best, best);
      opt.progress(progress_evaluations, progress_best, elapsed);
    };
  };
  const auto search_job = [&](std::size_t j) {
    const std::size_t c = j / static_cast<std::size_t>(searches);
    const int k = static_cast<int>(j % static_cast<std::size_t>(searches));
    outputs[c][static_cast<std::size_t>(k)] =
        SearchOf(*setups[c], k, config, train, valid, validation_names, opt, progress_of(c));
  };
  const std::size_t num_searches = setups.size() * static_cast<std::size_t>(searches);
  if (opt.exchange) {
    for (std::size_t j = 0; j < num_searches; ++j) search_job(j);
  } else {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_searches, 1), [&](const auto& range) {
        for (std::size_t j = range.begin(); j != range.end(); ++j) search_job(j);
      });
    });
  }
  return outputs;
}

// The limits `export` will check on the C controller, here on the C++ runs of
// the tuned gains: one line per failed held-out run.
std::vector<std::string> LimitFailures(const Evaluation& tuned, const std::vector<std::string>& names,
                                       const io::ValidationLimits& limits) {
  std::vector<std::string> failures;
  for (std::size_t i = 0; i < tuned.runs.size(); ++i) {
    const RunOutcome& r = tuned.runs[i];
    if (r.diverged) {
      failures.push_back(names[i] + ": diverged (" + r.divergence_reason + ")");
      continue;
    }
    for (const std::string& p : io::LimitProblems(r.metrics, limits)) {
      failures.push_back(names[i] + ": " + p);
    }
  }
  return failures;
}

// Penalised training cost with one gain moved by -/+ the step around the chosen
// optimum. The chosen search's convergence probes are the rows inside the box;
// steps beyond a bound (and every step when the probes are stale) are evaluated here.
std::vector<SensitivityRow> Sensitivity(const ControllerTuning& smc, const Evaluator& train, double step) {
  std::vector<SensitivityRow> rows;
  const ParameterSpace& space = *smc.space;
  const std::vector<double> values = space.ValuesOf(smc.tuned);
  const std::vector<CoordinateProbe>& probes = smc.search.probes;
  for (int i = 0; i < space.size(); ++i) {
    SensitivityRow row;
    row.label = space.parameters()[i].Label();
    row.value = values[i];
    for (int sign : {-1, 1}) {
      double& cost = sign < 0 ? row.cost_minus : row.cost_plus;
      const bool probed = !probes.empty() && (sign < 0 ? probes[i].in_box_minus : probes[i].in_box_plus);
      if (probed) {
        cost = sign < 0 ? probes[i].penalised_minus : probes[i].penalised_plus;
        continue;
      }
      std::vector<double> v = values;
      v[i] *= 1.0 + sign * step;
      if (v[i] < space.parameters()[i].lower || v[i] > space.parameters()[i].upper) row.outside_bounds = true;
      cost = train.Evaluate(space.ToGains(space.ToCoordinates(v))).penalised;
    }
    rows.push_back(row);
  }
  return rows;
}

// The one-line verdict: tuned against start on the held-out set (else training).
std::string Verdict(const TuningOutcome& out, const Evaluation& s0, const Evaluation& s1) {
  char buf[320];
  std::snprintf(buf, sizeof buf, ": tuned %.4g vs start %.4g (penalised cost; constraint violation %.3g vs %.3g)",
                s1.penalised, s0.penalised, s1.violation, s0.violation);
  std::string verdict =
      std::string(out.beats_start ? "the tuned gains BEAT the start gains"
                                  : "the tuned gains do NOT beat the start gains") +
      (out.has_validation ? " on the held-out set" : " on the training set (no held-out set configured)") + buf;
  if (out.smc.chosen < 0 && !out.smc.runs.empty()) {
    verdict += "; every search was worse than the start on the held-out set, so the start gains are returned";
  }
  if (out.time_limited) verdict += " [a wall-clock limit fired: this result depends on the machine's speed and load]";
  return verdict;
}

}  // namespace

TuningOutcome RunTuning(const TuningConfig& config, const TuningRunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  TuningOutcome out;
  out.config = config;
  const int threads = opt.threads >= 0 ? opt.threads : config.threads;
  const std::vector<Scenario> train_set = BuildScenarioSet(config.training);
  for (const Scenario& s : train_set) out.training_names.push_back(s.name);
  // One arena for every evaluation: the searches run side by side in it, each
  // evaluation's runs in an isolated region of it (Evaluator::Evaluate).
  const int arena_threads = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  const auto arena = std::make_shared<tbb::task_arena>(arena_threads);
  Evaluator train(train_set, config.cost, config.constraints, config.reference, arena_threads, opt.exchange, arena);
  out.threads = train.threads();
  std::unique_ptr<Evaluator> valid;
  if (!config.validation.trajectories.empty()) {
    const std::vector<Scenario> valid_set = BuildScenarioSet(config.validation);
    for (const Scenario& s : valid_set) out.validation_names.push_back(s.name);
    out.validation_scenarios = valid_set;
    valid = std::make_unique<Evaluator>(valid_set, config.cost, config.constraints, config.reference, arena_threads,
                                        opt.exchange, arena);
    out.has_validation = true;
  }

  const std::vector<ControllerJob> jobs = ControllerJobs(config, opt);
  std::vector<std::unique_ptr<ControllerSetup>> setups;
  for (const ControllerJob& job : jobs) {
    setups.push_back(std::make_unique<ControllerSetup>());
    PrepareController(job, train, valid.get(), opt, setups.back().get());
  }
  std::vector<std::vector<SearchOutput>> outputs =
      RunSearches(setups, config, train, valid.get(), out.validation_names, opt, *arena);

  SearchStats stats;
  out.smc = FinishController(*setups[0], outputs[0], &stats);
  out.diverged_candidates = stats.diverged_candidates;
  out.diverged_per_scenario = stats.diverged_per_scenario;
  const bool interrupted = out.smc.search.interrupted;
  out.time_limited = out.smc.time_limited;
  // A stopped main search skips the comparison (its contenders were stopped too).
  if (!interrupted) {
    for (std::size_t c = 1; c < jobs.size(); ++c) {
      SearchStats k_stats;
      out.contenders.push_back(FinishController(*setups[c], outputs[c], &k_stats));
      out.time_limited = out.time_limited || out.contenders.back().time_limited;
    }
  }

  const Evaluation& s0 = out.has_validation ? *out.smc.valid_start : out.smc.train_start;
  const Evaluation& s1 = out.has_validation ? *out.smc.valid_tuned : out.smc.train_tuned;
  out.beats_start = Beats(s1, s0);
  if (out.has_validation) out.limit_failures = LimitFailures(s1, out.validation_names, config.validation_limits);

  if (config.sensitivity && !interrupted && out.smc.chosen >= 0) {
    out.sensitivity = Sensitivity(out.smc, train, config.sensitivity_step);
  }
  for (const ControllerTuning& k : out.contenders) out.comparison.push_back(Compare(out.smc, k, out.has_validation));

  out.verdict = Verdict(out, s0, s1);

  // The tracking figure: the first held-out scenario, else the first training one.
  const Evaluator& shown = valid ? *valid : train;
  out.tracking_scenario = shown.scenarios().front().name;
  out.tracking_start = shown.RunLogged(out.smc.start, 0);
  out.tracking_tuned = shown.RunLogged(out.smc.tuned, 0);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace quadsmc::tuning
