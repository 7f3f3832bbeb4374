// Sweeps across MPI ranks: rank 0 hands out chunks of samples from a dynamic
// queue, computes chunks itself between messages, and writes the results in
// sample order; the files are the same bytes as one process writes.
#pragma once

#include <string>

#include "quadsmc/sweep/sweep.h"

namespace quadsmc::sweep {

/// True when this build has MPI.
bool MpiAvailable();

/// MPI for the lifetime of the object, when the process was started by an MPI
/// launcher (mpirun, mpiexec, srun); otherwise nothing, and rank 0 of 1.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// True on every rank when every rank passed `ok` (a collective call).
  bool AllOk(bool ok) const;
  /// Ends every rank of the job (a rank that cannot go on).
  [[noreturn]] void Abort(int code) const;

 private:
  bool active_{false};
  int rank_{0}, size_{1};
};

/// The sweep across the session's ranks; call on every rank. Rank 0 returns
/// the totals and has written `o.out_dir`; the other ranks return zeros.
SweepTotals RunSweepMpi(const MpiSession& mpi, const SweepConfig& c, const SweepOptions& o);

}  // namespace quadsmc::sweep
