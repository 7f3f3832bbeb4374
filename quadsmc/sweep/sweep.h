// Running a sweep: evaluating chunks of samples, streaming their results to
// disk in sample order, and the summary, report and replay files.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "quadsmc/core/simulator.h"
#include "quadsmc/sweep/sampler.h"
#include "quadsmc/sweep/sweep_config.h"

namespace quadsmc::sweep {

/// What one sample gives: every metric, divergence and the verdict.
struct SampleOutcome {
  long index{0};
  bool diverged{false};
  double diverged_at_s{0.0};
  bool pass{false};
  /// Largest ratio of a metric to its limit (inf when diverged); > 1 fails.
  double severity{0.0};
  std::vector<double> metrics;  ///< in MetricNames() order
  /// The drawn inputs (drawn once, where the sample is flown; the writer reuses them).
  SampleDraw draw;
};

/// samples.csv names of the metric columns (unit in the name).
const std::vector<std::string>& MetricNames();
/// Column of the failure metric (late-half position RMS) in MetricNames().
inline constexpr int kFailureMetric = 0;

/// The outcome of one simulated scenario under the sweep's limits.
SampleOutcome Assess(long index, const SimulationResult& r, const io::ValidationLimits& limits);

/// Which simulator flies the samples that the batched engine supports.
enum class Engine {
  kBatch,   ///< SimulateBatch lanes for every batchable sample, Simulate() for the others
  kScalar,  ///< Simulate() (or SimulateEstimated()) for every sample
};

/// The scenario of sample `index`; throws std::runtime_error when it is not valid.
Scenario SampleScenario(const SweepConfig& c, long index);
/// The same for a sample already drawn (`d` = DrawSample(c, d.index)).
Scenario SampleScenario(const SweepConfig& c, const SampleDraw& d);

/// True when sample `s` flies in a batch lane under `engine`: decided by the
/// sample alone (its state source, integrator and controller), never by its
/// neighbours, so a sample's result does not depend on how samples are grouped.
bool FliesInBatch(const Scenario& s, Engine engine);

/// Runs the scenario of sample `index` with Simulate() or SimulateEstimated().
SampleOutcome RunSample(const SweepConfig& c, long index);

/// Evaluates samples [first, first + count) into out[0..count): the batchable
/// ones in SimulateBatch lanes (grouped by compatible rates and duration, in
/// blocks of kBatchLanes run as parallel tasks of the current TBB arena), the
/// others with Simulate(). Every outcome is bit-identical whatever `first`,
/// `count`, the thread count or the SIMD width.
void EvaluateChunk(const SweepConfig& c, Engine engine, long first, long count, SampleOutcome* out);

/// Lanes per SimulateBatch call inside a chunk: the widest SIMD width (AVX-512),
/// so that no call pads more than its last vector.
inline constexpr std::size_t kBatchLanes = 8;

/// Flat form of outcomes for messages between processes (bit-exact doubles;
/// the seeds travel as their bit patterns). `inputs`: SweepConfig::inputs.size().
std::vector<double> PackOutcomes(const std::vector<SampleOutcome>& v);
std::vector<SampleOutcome> UnpackOutcomes(const std::vector<double>& flat, std::size_t inputs);

struct SweepOptions {
  std::string out_dir;
  long samples{0};  ///< 0: the config's count
  int threads{0};   ///< 0: all cores (one process), 1 per rank under MPI
  bool plots{true};
  bool progress{true};     ///< progress line on stderr (rank 0)
  int worst{5};            ///< how many worst samples get a replay file
  std::string gains_note;  ///< where the gains came from, for the report
  Engine engine{Engine::kBatch};
};

struct SweepTotals {
  long samples{0}, passed{0}, diverged{0};
};

/// Receives outcomes strictly in sample order and writes every output into
/// `dir` (a folder that the caller renames into place when Finish() returns).
class ResultSink {
 public:
  ResultSink(const SweepConfig& c, const SweepOptions& o, std::string dir, long total);
  ~ResultSink();
  ResultSink(const ResultSink&) = delete;
  ResultSink& operator=(const ResultSink&) = delete;
  void Consume(const SampleOutcome& r);
  SweepTotals Finish();
  long consumed() const;

 private:
  struct Impl;
  Impl* impl_;
};

/// One process: chunks of samples on `threads` threads, written in order
/// through a bounded window of chunks.
void RunLocal(const SweepConfig& c, const SweepOptions& o, long total, ResultSink* sink);

/// Chunk size and window shared by the local and MPI runners (outputs do not
/// depend on them). A chunk is the unit of the MPI queue and holds 8 batch blocks.
inline constexpr long kChunkSamples = 64;
inline constexpr long kWindowChunks = 32;

/// SIGINT and SIGTERM (Ctrl-C, mpirun when a rank dies, scancel) stop the
/// sweep between chunks: the work folder is removed and RunSweep throws.
void InstallStopHandlers();
bool StopRequested();
/// Throws std::runtime_error when a stop was requested.
void ThrowIfStopped();

/// Whole sweep in one process: temporary folder, RunLocal, rename into place.
SweepTotals RunSweep(const SweepConfig& c, const SweepOptions& o);

}  // namespace quadsmc::sweep
