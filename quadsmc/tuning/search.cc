#include "quadsmc/tuning/search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlopt.h>

#include "quadsmc/tuning/constraints.h"

namespace quadsmc::tuning {

double PointValue::Violation() const {
  double v = 0.0;
  for (double g : constraints) v += std::max(0.0, g);
  return v;
}

bool IsKnownAlgorithm(const std::string& name) {
  return nlopt_algorithm_from_string(name.c_str()) != static_cast<nlopt_algorithm>(-1);
}

bool NeedsGradient(const std::string& name) { return name.size() > 1 && name[1] == 'D'; }

namespace {

using Clock = std::chrono::steady_clock;

// State shared by the NLopt callbacks of one search.
struct Context {
  const SearchProblem* problem{nullptr};
  const SearchSettings* settings{nullptr};
  const SearchHooks* hooks{nullptr};
  SearchResult* result{nullptr};
  nlopt_opt opt{nullptr};
  bool constrained{false};
  Clock::time_point t0;
  // The point last evaluated, so that constraint callbacks at the same x reuse it.
  std::vector<double> last_u;
  PointValue last_value;
  bool have_last{false};
  bool have_best{false};
  // While probing (convergence check) the best point is not moved behind the check's back.
  bool probing{false};
  // Every point evaluated, in order, for the restarts' choice of distinct candidates.
  std::vector<HistoryEntry> seen;
};

double Penalised(const PointValue& v, double w) { return v.objective + w * v.Violation(); }

// Feasibility first, then objective.
bool Better(const PointValue& a, const PointValue& b) {
  const double va = a.Violation(), vb = b.Violation();
  if (va != vb) return va < vb;
  return a.objective < b.objective;
}

const PointValue& EvaluateAt(Context& c, const double* x, unsigned n) {
  std::vector<double> u(x, x + n);
  if (c.have_last && u == c.last_u) return c.last_value;
  if (c.hooks->stop && c.hooks->stop->load()) {
    c.result->interrupted = true;
    nlopt_force_stop(c.opt);
    c.last_u = u;
    c.last_value.objective = c.have_best ? c.result->best_penalised * 10.0 + 1.0 : 1e300;
    c.last_value.constraints.assign(c.problem->num_constraints, 0.0);
    c.have_last = false;  // never reuse a placeholder value
    return c.last_value;
  }
  PointValue v;
  bool cached = false;
  if (c.hooks->cache) {
    if (auto it = c.hooks->cache->find(u); it != c.hooks->cache->end()) {
      v = it->second;
      cached = true;
    }
  }
  if (!cached) {
    v = c.problem->function(u);
    if (static_cast<int>(v.constraints.size()) != c.problem->num_constraints) {
      throw std::logic_error("Search: the function returned the wrong number of constraints");
    }
    if (c.hooks->record) c.hooks->record(HistoryEntry{u, v});
  } else {
    ++c.result->replayed;
  }
  SearchResult& r = *c.result;
  ++r.evaluations;
  const double pen = Penalised(v, c.settings->penalty_weight);
  c.seen.push_back(HistoryEntry{u, v});
  if (!c.probing && (!c.have_best || Better(v, r.best))) {
    r.best = v;
    r.best_u = u;
    r.best_penalised = pen;
    c.have_best = true;
  }
  r.trace.push_back(pen);
  r.best_trace.push_back(r.best_penalised);
  if (c.hooks->progress) {
    c.hooks->progress(r.evaluations, r.best_penalised, std::chrono::duration<double>(Clock::now() - c.t0).count());
  }
  c.last_u = std::move(u);
  c.last_value = std::move(v);
  c.have_last = true;
  return c.last_value;
}

double Objective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms only
  auto& c = *static_cast<Context*>(data);
  const PointValue& v = EvaluateAt(c, x, n);
  return c.constrained ? v.objective : Penalised(v, c.settings->penalty_weight);
}

struct ConstraintData {
  Context* context;
  int index;
};

double Constraint(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;
  auto& d = *static_cast<ConstraintData*>(data);
  return EvaluateAt(*d.context, x, n).constraints[static_cast<std::size_t>(d.index)];
}

std::string ResultName(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stopval reached";
    case NLOPT_FTOL_REACHED: return "ftol reached";
    case NLOPT_XTOL_REACHED: return "xtol reached";
    case NLOPT_MAXEVAL_REACHED: return "max evaluations reached";
    case NLOPT_MAXTIME_REACHED: return "max time reached";
    case NLOPT_FAILURE: return "failure";
    case NLOPT_INVALID_ARGS: return "invalid arguments";
    case NLOPT_OUT_OF_MEMORY: return "out of memory";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited";
    case NLOPT_FORCED_STOP: return "stopped";
    default: return "result " + std::to_string(static_cast<int>(r));
  }
}

double Elapsed(const Context& c) { return std::chrono::duration<double>(Clock::now() - c.t0).count(); }

// One NLopt run of a stage from x0 (nudged into the interior).
StageReport RunStage(Context& c, const StageSettings& st, std::uint64_t seed, std::vector<double> x) {
  const SearchProblem& p = *c.problem;
  const SearchSettings& s = *c.settings;
  SearchResult& result = *c.result;
  const std::size_t n = p.start.size();
  StageReport rep;
  rep.algorithm = st.algorithm;
  double time_left = 0.0;
  if (s.max_time_s > 0.0) {
    time_left = s.max_time_s - Elapsed(c);
    if (time_left <= 0.0) {
      rep.stop_reason = "skipped: search time limit reached";
      rep.best_after = result.best_penalised;
      result.time_limited = true;
      return rep;
    }
  }
  const double stage_time =
      st.max_time_s > 0.0 ? (time_left > 0.0 ? std::min(time_left, st.max_time_s) : st.max_time_s) : time_left;
  nlopt_opt opt = nlopt_create(nlopt_algorithm_from_string(st.algorithm.c_str()), static_cast<unsigned>(n));
  c.opt = opt;
  c.constrained = s.use_nlopt_constraints && p.num_constraints > 0 && AlgorithmSupportsConstraints(st.algorithm);
  rep.constrained = c.constrained;
  nlopt_set_lower_bounds(opt, p.lower.data());
  nlopt_set_upper_bounds(opt, p.upper.data());
  nlopt_set_min_objective(opt, Objective, &c);
  std::vector<ConstraintData> cdata;
  if (c.constrained) {
    cdata.reserve(static_cast<std::size_t>(p.num_constraints));
    for (int j = 0; j < p.num_constraints; ++j) cdata.push_back({&c, j});
    // 1e-6 relative: constraints are g = value / limit - 1.
    for (auto& d : cdata) nlopt_add_inequality_constraint(opt, Constraint, &d, 1e-6);
  }
  nlopt_set_maxeval(opt, st.max_evaluations);
  if (stage_time > 0.0) nlopt_set_maxtime(opt, stage_time);
  if (st.xtol_rel > 0.0) nlopt_set_xtol_rel(opt, st.xtol_rel);
  if (st.ftol_rel > 0.0) nlopt_set_ftol_rel(opt, st.ftol_rel);
  if (st.population > 0) nlopt_set_population(opt, static_cast<unsigned>(st.population));
  if (st.initial_step > 0.0) {
    std::vector<double> dx(n);
    for (std::size_t i = 0; i < n; ++i) dx[i] = st.initial_step * (p.upper[i] - p.lower[i]);
    nlopt_set_initial_step(opt, dx.data());
  }
  // Each stage reseeds NLopt's global generator: the search is a function of the seed.
  nlopt_srand(static_cast<unsigned long>(seed));
  // Local methods need an interior start; nudge points on a bound inwards.
  for (std::size_t i = 0; i < n; ++i) {
    const double margin = 1e-9 * (p.upper[i] - p.lower[i]);
    x[i] = std::clamp(x[i], p.lower[i] + margin, p.upper[i] - margin);
  }
  double f = 0.0;
  const int before = result.evaluations;
  const nlopt_result code = nlopt_optimize(opt, x.data(), &f);
  nlopt_destroy(opt);
  c.opt = nullptr;
  c.have_last = false;
  rep.evaluations = result.evaluations - before;
  rep.stop_reason = result.interrupted ? "interrupted (Ctrl-C)" : ResultName(code);
  if (code == NLOPT_MAXTIME_REACHED) result.time_limited = true;
  rep.best_after = result.best_penalised;
  return rep;
}

// Max-norm distance as a share of the box.
double BoxDistance(const SearchProblem& p, const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]) / (p.upper[i] - p.lower[i]));
  return d;
}

// The best evaluated point (feasibility first) at least restart_distance from every point in `taken`.
const std::vector<double>* NextDistinctCandidate(const Context& c, const std::vector<std::vector<double>>& taken) {
  const HistoryEntry* pick = nullptr;
  for (const HistoryEntry& e : c.seen) {
    if (pick && !Better(e.value, pick->value)) continue;
    bool far = true;
    for (const auto& t : taken) far = far && BoxDistance(*c.problem, e.u, t) >= c.settings->restart_distance;
    if (far) pick = &e;
  }
  return pick ? &pick->u : nullptr;
}

// Probes every coordinate step at the best point. Returns the best improving
// neighbour (Better and cheaper by more than the tolerance), if any.
std::optional<HistoryEntry> Probe(Context& c) {
  const SearchProblem& p = *c.problem;
  SearchResult& r = *c.result;
  const double w = c.settings->penalty_weight;
  const std::vector<double> x = r.best_u;
  const double base = r.best_penalised;
  r.probes.assign(x.size(), CoordinateProbe{});
  r.improving_coordinate = -1;
  r.improving_sign = 0;
  r.improving_share = 0.0;
  std::optional<HistoryEntry> found;
  c.probing = true;
  for (std::size_t i = 0; i < x.size() && !r.interrupted; ++i) {
    for (int sign : {-1, 1}) {
      CoordinateProbe& pr = r.probes[i];
      const auto u = p.neighbour(x, static_cast<int>(i), sign);
      bool& in_box = sign < 0 ? pr.in_box_minus : pr.in_box_plus;
      double& pen = sign < 0 ? pr.penalised_minus : pr.penalised_plus;
      in_box = u.has_value();
      pen = std::numeric_limits<double>::quiet_NaN();
      if (!u) continue;
      const PointValue v = EvaluateAt(c, u->data(), static_cast<unsigned>(u->size()));
      if (r.interrupted) break;
      pen = Penalised(v, w);
      const double share = (base - pen) / std::max(std::fabs(base), 1e-300);
      if (Better(v, r.best) && share > c.settings->convergence_tolerance && share > r.improving_share) {
        r.improving_coordinate = static_cast<int>(i);
        r.improving_sign = sign;
        r.improving_share = share;
        found = HistoryEntry{*u, v};
      }
    }
  }
  c.probing = false;
  c.have_last = false;
  return found;
}

// The convergence check, which is also the last polish: probe every coordinate
// step; while one improves by more than the tolerance, take it (and keep going
// along it while that still improves), then probe again: a compass search on the
// check's own step, at most convergence_rounds moves. Converged when a probe
// finds no improving step.
void CheckConvergence(Context& c) {
  const SearchSettings& s = *c.settings;
  const SearchProblem& p = *c.problem;
  SearchResult& r = *c.result;
  r.convergence_checked = true;
  for (int round = 0;; ++round) {
    if (s.max_time_s > 0.0 && Elapsed(c) >= s.max_time_s) {
      r.time_limited = true;
      r.converged = false;
      return;
    }
    const std::optional<HistoryEntry> step = Probe(c);
    if (r.interrupted) {
      r.converged = false;
      return;
    }
    if (!step) {
      r.converged = true;
      return;
    }
    // Take the improving step (a better point is never thrown away).
    r.best = step->value;
    r.best_u = step->u;
    r.best_penalised = Penalised(step->value, s.penalty_weight);
    if (round >= s.convergence_rounds) {
      // Out of moves: the probes described the point before this step, so drop
      // them; improving_* says which step still helped.
      r.converged = false;
      r.probes.clear();
      return;
    }
    ++r.polish_rounds;
    // Further along the same step while it keeps improving by more than the tolerance.
    for (;;) {
      const auto u = p.neighbour(r.best_u, r.improving_coordinate, r.improving_sign);
      if (!u || r.interrupted) break;
      const double before = r.best_penalised;
      EvaluateAt(c, u->data(), static_cast<unsigned>(u->size()));
      if (r.best_u != *u || (before - r.best_penalised) <= s.convergence_tolerance * std::fabs(before)) break;
    }
  }
}
}  // namespace

SearchResult Search(const SearchProblem& p, const SearchSettings& s, const SearchHooks& hooks) {
  const std::size_t n = p.start.size();
  if (n == 0 || p.lower.size() != n || p.upper.size() != n) throw std::invalid_argument("Search: empty or inconsistent box");
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p.lower[i] < p.upper[i])) throw std::invalid_argument("Search: lower bound not below upper bound");
  }
  if (s.stages.empty()) throw std::invalid_argument("Search: no stages");
  for (const StageSettings& st : s.stages) {
    if (!IsKnownAlgorithm(st.algorithm)) throw std::invalid_argument("unknown NLopt algorithm '" + st.algorithm + "'");
    if (NeedsGradient(st.algorithm)) throw std::invalid_argument(st.algorithm + " needs gradients; use an LN_ or GN_ algorithm");
    if (st.algorithm.find("AUGLAG") != std::string::npos || st.algorithm.find("MLSL") != std::string::npos) {
      throw std::invalid_argument(st.algorithm + " needs a subsidiary optimizer, which the tuner does not configure");
    }
  }
  SearchResult result;
  Context c;
  c.problem = &p;
  c.settings = &s;
  c.hooks = &hooks;
  c.result = &result;
  c.t0 = Clock::now();
  std::vector<double> x(p.start.size());
  for (std::size_t i = 0; i < n; ++i) x[i] = std::clamp(p.start[i], p.lower[i], p.upper[i]);

  // Evaluate the start, so the best point is never worse than the start.
  EvaluateAt(c, x.data(), static_cast<unsigned>(n));

  for (std::size_t k = 0; k < s.stages.size() && !result.interrupted; ++k) {
    result.stages.push_back(RunStage(c, s.stages[k], s.seed + k, result.best_u));
  }
  // Restarts of the last stage from the best distinct candidates.
  const StageSettings& last = s.stages.back();
  std::vector<std::vector<double>> polished{result.best_u};
  for (int r = 0; r < s.restarts && !result.interrupted; ++r) {
    const std::vector<double>* from = NextDistinctCandidate(c, polished);
    if (!from) break;
    polished.push_back(*from);
    const std::vector<double> x0 = *from;  // c.seen grows during the stage
    StageReport rep = RunStage(c, last, s.seed + s.stages.size() + static_cast<std::uint64_t>(r), x0);
    rep.algorithm += " (restart " + std::to_string(r + 1) + ")";
    result.stages.push_back(rep);
    ++result.restarts;
  }
  if (p.neighbour && !result.interrupted) CheckConvergence(c);
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - c.t0).count();
  return result;
}

}  // namespace quadsmc::tuning
