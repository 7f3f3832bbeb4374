// The optimizer: NLopt stages (e.g. a global search, then a local polish) on
// a box in search coordinates, with inequality constraints where the
// algorithm takes them and penalties otherwise, an evaluation cache that
// makes resuming a replay, and a stop flag for Ctrl-C.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace quadsmc::tuning {

/// Value of the problem at one point: objective and constraints g <= 0.
struct PointValue {
  double objective{0.0};
  std::vector<double> constraints;
  double Violation() const;
};

struct StageSettings {
  std::string algorithm{"GN_CRS2_LM"};  ///< an NLopt algorithm name, e.g. LN_BOBYQA
  int max_evaluations{200};
  double max_time_s{0.0};                ///< 0: no limit of its own
  double xtol_rel{1e-4};
  double ftol_rel{0.0};
  int population{0};                     ///< 0: NLopt's default
  double initial_step{0.0};              ///< local algorithms: fraction of the box; 0: NLopt's default
};

struct SearchSettings {
  std::vector<StageSettings> stages;
  std::uint64_t seed{1};
  double max_time_s{0.0};                ///< whole search; 0: none. A time limit makes results timing-dependent.
  bool use_nlopt_constraints{true};      ///< false: penalties only
  double penalty_weight{10.0};
  /// After the stages: this many reruns of the last (local) stage, each from the
  /// next-best evaluated point that lies at least restart_distance (a fraction of
  /// the box, in the max norm) from the best and from the earlier restart points.
  int restarts{0};
  double restart_distance{0.1};
  /// The convergence check (needs SearchProblem::neighbour): a coordinate step that
  /// lowers the penalised cost by more than this share means "not converged".
  double convergence_tolerance{1e-3};
  /// The check is also the final polish, a compass search on its own step: at
  /// most this many improving steps are taken before the search gives up and
  /// reports "not converged".
  int convergence_rounds{8};
};

struct SearchProblem {
  std::vector<double> lower, upper, start;
  int num_constraints{0};
  std::function<PointValue(const std::vector<double>&)> function;
  /// The coordinate step of the convergence check: the point u with coordinate i
  /// moved by one step down (sign -1) or up (+1), or nullopt when that leaves the
  /// box. Empty: no convergence check.
  std::function<std::optional<std::vector<double>>(const std::vector<double>& u, int i, int sign)> neighbour;
};

/// The convergence check at one point: penalised cost one step down and up each coordinate.
struct CoordinateProbe {
  bool in_box_minus{false}, in_box_plus{false};
  double penalised_minus{0.0}, penalised_plus{0.0};  ///< NaN when out of the box
};

/// One evaluated point, as kept in the history.
struct HistoryEntry {
  std::vector<double> u;
  PointValue value;
};

/// Points already evaluated (from a history file): looked up bit-exactly.
using EvaluationCache = std::map<std::vector<double>, PointValue>;

struct SearchHooks {
  const std::atomic<bool>* stop{nullptr};
  /// After each new point: evaluation number, best penalised cost so far, seconds since start.
  std::function<void(int, double, double)> progress;
  /// After each new (not cached) evaluation, e.g. to append to a history file.
  std::function<void(const HistoryEntry&)> record;
  const EvaluationCache* cache{nullptr};
};

struct StageReport {
  std::string algorithm;
  bool constrained{false};  ///< constraints passed to NLopt (else penalised)
  int evaluations{0};
  std::string stop_reason;
  double best_after{0.0};
};

struct SearchResult {
  std::vector<double> best_u;
  PointValue best;
  double best_penalised{0.0};
  int evaluations{0};        ///< points evaluated (cached replays included)
  int replayed{0};           ///< of those, served from the cache
  std::vector<double> trace;       ///< penalised cost of each evaluation
  std::vector<double> best_trace;  ///< best-so-far after each evaluation
  std::vector<StageReport> stages;
  bool interrupted{false};
  /// A wall-clock limit ended a stage or skipped one: the result depends on the machine's speed and load.
  bool time_limited{false};
  bool convergence_checked{false};
  /// No coordinate step improves the penalised cost at best_u by more than the tolerance.
  bool converged{false};
  std::vector<CoordinateProbe> probes;  ///< at best_u, one per coordinate (when checked)
  /// Not converged: the best improving step at the last check (coordinate, sign, relative gain).
  int improving_coordinate{-1};
  int improving_sign{0};
  double improving_share{0.0};
  int polish_rounds{0};  ///< improving steps the convergence check took
  int restarts{0};       ///< restarts actually run (distinct candidates found)
  double wall_time_s{0.0};
};

/// True if NLopt knows the algorithm name (as in nlopt_algorithm_to_string).
bool IsKnownAlgorithm(const std::string& name);
/// True for algorithms that need gradients (the tuner has none).
bool NeedsGradient(const std::string& name);

/// Runs the stages in order; each starts from the best point so far. Then the
/// restarts of the last stage, then the convergence check (a compass search of
/// at most convergence_rounds improving steps).
/// The best point is ranked feasibility first (lowest violation, then lowest
/// objective), so a penalty weight never trades a violation for cost.
/// Everything is decided by evaluation counts and tolerances; only an explicit
/// max_time_s brings the clock in (and sets time_limited when it fires).
/// Throws std::invalid_argument for an unknown algorithm or bad box.
SearchResult Search(const SearchProblem& problem, const SearchSettings& settings, const SearchHooks& hooks = {});

}  // namespace quadsmc::tuning
