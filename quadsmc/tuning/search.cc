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
  if (!c.have_best || Better(v, r.best)) {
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

}  // namespace

SearchResult Search(const SearchProblem& p, const SearchSettings& s, const SearchHooks& hooks) {
  const std::size_t n = p.start.size();
  if (n == 0 || p.lower.size() != n || p.upper.size() != n) throw std::invalid_argument("Search: empty or inconsistent box");
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p.lower[i] < p.upper[i])) throw std::invalid_argument("Search: lower bound not below upper bound");
  }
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
    const StageSettings& st = s.stages[k];
    StageReport rep;
    rep.algorithm = st.algorithm;
    const double elapsed = std::chrono::duration<double>(Clock::now() - c.t0).count();
    double time_left = 0.0;
    if (s.max_time_s > 0.0) {
      time_left = s.max_time_s - elapsed;
      if (time_left <= 0.0) {
        rep.stop_reason = "skipped: search time limit reached";
        rep.best_after = result.best_penalised;
        result.stages.push_back(rep);
        continue;
      }
    }
    const double stage_time = st.max_time_s > 0.0 ? (time_left > 0.0 ? std::min(time_left, st.max_time_s) : st.max_time_s)
                                                    : time_left;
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
    nlopt_srand(static_cast<unsigned long>(s.seed + k));
    x = result.best_u;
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
    rep.best_after = result.best_penalised;
    result.stages.push_back(rep);
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - c.t0).count();
  return result;
}

}  // namespace quadsmc::tuning
