// The tuner's scenario runs spread over MPI ranks: every rank runs the same
// deterministic search, simulates its share of each evaluation's scenarios
// and receives the others' results, so every rank reduces the same numbers
// and the gains are the same bytes as one process computes.
#pragma once

#include <vector>

#include "quadsmc/sweep/mpi_runner.h"
#include "quadsmc/tuning/evaluator.h"

namespace quadsmc::sweep {

/// What the cost and constraints read of a run (flags, times, the reason and
/// the metrics; no log), as bytes, and back.
std::vector<char> PackRunResult(const SimulationResult& r);
/// Reads one packed result at `*offset` and advances it; throws std::runtime_error on short input.
SimulationResult UnpackRunResult(const std::vector<char>& bytes, std::size_t* offset);

/// tuning::RunExchange over the ranks of an active MpiSession (one process: size 1, nothing exchanged).
class MpiRunExchange final : public tuning::RunExchange {
 public:
  explicit MpiRunExchange(const MpiSession& mpi) : mpi_(mpi) {}
  int rank() const override { return mpi_.rank(); }
  int size() const override { return mpi_.size(); }
  void AllGather(std::vector<SimulationResult>* results, const std::vector<int>& owner) const override;

 private:
  const MpiSession& mpi_;
};

}  // namespace quadsmc::sweep
