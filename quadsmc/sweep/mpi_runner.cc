#include "quadsmc/sweep/mpi_runner.h"

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <stdexcept>
#include <thread>

#include <oneapi/tbb/task_arena.h>

#include "quadsmc/io/atomic_file.h"

#ifdef QUADSMC_HAVE_MPI
#include <mpi.h>
#endif

namespace quadsmc::sweep {

namespace {

bool StartedByLauncher() {
  // OpenMPI's mpirun/mpiexec, PMIx (srun --mpi=pmix) and PMI-1/2 launchers.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

}  // namespace

#ifndef QUADSMC_HAVE_MPI

bool MpiAvailable() { return false; }
MpiSession::MpiSession() {
  if (StartedByLauncher()) {
    std::cerr << "quadsmc: warning: started by an MPI launcher, but this build has no MPI support; every rank "
                 "runs the whole sweep alone\n";
  }
}
MpiSession::~MpiSession() = default;
bool MpiSession::AllOk(bool ok) const { return ok; }
void MpiSession::Abort(int code) const { std::exit(code); }
SweepTotals RunSweepMpi(const MpiSession&, const SweepConfig& c, const SweepOptions& o) { return RunSweep(c, o); }

#else

bool MpiAvailable() { return true; }

MpiSession::MpiSession() {
  if (!StartedByLauncher()) return;
  int provided = 0;
  // Only the main thread calls MPI; TBB threads inside a rank never do.
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  active_ = true;
}

MpiSession::~MpiSession() {
  if (!active_) return;
  // MPI_Finalize synchronises the ranks by polling: a worker that finishes first
  // would spin a core while rank 0 still writes the outputs. Meet in a barrier
  // that is polled with sleeps instead, then finalise.
  MPI_Request barrier;
  MPI_Ibarrier(MPI_COMM_WORLD, &barrier);
  for (int done = 0; !done;) {
    MPI_Test(&barrier, &done, MPI_STATUS_IGNORE);
    if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  MPI_Finalize();
}

bool MpiSession::AllOk(bool ok) const {
  if (!active_) return ok;
  int mine = ok ? 1 : 0, all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return all == 1;
}

void MpiSession::Abort(int code) const {
  if (active_) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

namespace {

enum Tag : int { kRequest = 1, kAssign = 2, kStop = 3, kResult = 4 };
// Each worker keeps two requests outstanding, so that its next chunk is
// already waiting when it finishes one (rank 0 serves between its own chunks).
constexpr int kTokens = 2;

// Waits for a message without spinning a core: OpenMPI's blocking receive
// polls, which would steal the CPU of a rank that computes on the same node.
MPI_Status WaitForMessage() {
  MPI_Status st;
  int flag = 0;
  for (;;) {
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) return st;
    ThrowIfStopped();
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

// Threads per rank: the ones asked for, else one (a rank per core is the usual start).
int RankThreads(const SweepOptions& o) { return o.threads > 0 ? o.threads : 1; }

void Worker(const SweepConfig& c, const SweepOptions& o) {
  // A chunk's batch blocks and scalar samples run on this rank's threads.
  tbb::task_arena arena(RankThreads(o));
  for (int t = 0; t < kTokens; ++t) MPI_Send(nullptr, 0, MPI_LONG, 0, kRequest, MPI_COMM_WORLD);
  int outstanding = kTokens;
  while (outstanding > 0) {
    const MPI_Status st = WaitForMessage();
    long chunk[2] = {0, 0};  // first sample, count
    MPI_Recv(chunk, 2, MPI_LONG, 0, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    --outstanding;
    if (st.MPI_TAG == kStop) continue;
    std::vector<SampleOutcome> out(static_cast<std::size_t>(chunk[1]));
    arena.execute([&] { EvaluateChunk(c, o.engine, chunk[0], chunk[1], out.data()); });
    const std::vector<double> flat = PackOutcomes(out);
    MPI_Send(flat.data(), static_cast<int>(flat.size()), MPI_DOUBLE, 0, kResult, MPI_COMM_WORLD);
    ++outstanding;  // a result is also a request for the next chunk
  }
}

void Coordinator(const MpiSession& mpi, const SweepConfig& c, const SweepOptions& o, long total, ResultSink* sink) {
  tbb::task_arena arena(RankThreads(o));
  const long chunks = (total + kChunkSamples - 1) / kChunkSamples;
  long next_chunk = 0, next_write = 0;
  std::map<long, std::vector<SampleOutcome> > done;  // reorder buffer, at most kWindowChunks entries
  std::vector<int> deferred;                         // ranks waiting for a chunk
  std::vector<int> stops(static_cast<std::size_t>(mpi.size()), 0);
  int stops_left = (mpi.size() - 1) * kTokens;

  auto can_hand_out = [&] { return next_chunk < chunks && next_chunk - next_write < kWindowChunks; };
  auto reply = [&](int rank) {
    if (can_hand_out()) {
      long msg[2] = {next_chunk * kChunkSamples, std::min(kChunkSamples, total - next_chunk * kChunkSamples)};
      ++next_chunk;
      MPI_Send(msg, 2, MPI_LONG, rank, kAssign, MPI_COMM_WORLD);
    } else if (next_chunk >= chunks) {
      long msg[2] = {0, 0};
      MPI_Send(msg, 2, MPI_LONG, rank, kStop, MPI_COMM_WORLD);
      --stops_left;
    } else {
      deferred.push_back(rank);  // the window is full: wait for the head chunk
    }
  };
  auto flush = [&] {
    for (auto it = done.find(next_write); it != done.end(); it = done.find(next_write)) {
      for (const SampleOutcome& r : it->second) sink->Consume(r);
      done.erase(it);
      ++next_write;
    }
    std::vector<int> waiting;
    waiting.swap(deferred);
    for (int r : waiting) reply(r);
  };
  auto serve = [&](bool block) {
    for (;;) {
      MPI_Status st;
      int flag = 0;
      if (block) {
        st = WaitForMessage();
        flag = 1;
        block = false;
      } else {
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      }
      if (!flag) return;
      if (st.MPI_TAG == kRequest) {
        MPI_Recv(nullptr, 0, MPI_LONG, st.MPI_SOURCE, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      } else {
        int n = 0;
        MPI_Get_count(&st, MPI_DOUBLE, &n);
        std::vector<double> flat(static_cast<std::size_t>(n));
        MPI_Recv(flat.data(), n, MPI_DOUBLE, st.MPI_SOURCE, kResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        std::vector<SampleOutcome> v = UnpackOutcomes(flat, c.inputs.size());
        if (v.empty()) throw std::runtime_error("empty result message");
        done[v.front().index / kChunkSamples] = std::move(v);
      }
      reply(st.MPI_SOURCE);
      flush();
    }
  };

  // Rank 0 computes too, one chunk at a time, serving the queue in between.
  std::vector<SampleOutcome> own(static_cast<std::size_t>(kChunkSamples));
  while (next_write < chunks || stops_left > 0) {
    ThrowIfStopped();
    serve(false);
    if (can_hand_out()) {
      const long k = next_chunk++;
      const long first = k * kChunkSamples, n = std::min(kChunkSamples, total - first);
      arena.execute([&] { EvaluateChunk(c, o.engine, first, n, own.data()); });
      done[k] = std::vector<SampleOutcome>(own.begin(), own.begin() + n);
      flush();
    } else if (next_write < chunks || stops_left > 0) {
      serve(true);
    }
  }
}

}  // namespace

SweepTotals RunSweepMpi(const MpiSession& mpi, const SweepConfig& c, const SweepOptions& o) {
  if (!mpi.active() || mpi.size() == 1) {
    if (mpi.rank() != 0) return {};
  }
  const long total = o.samples > 0 ? o.samples : c.samples;
  if (mpi.rank() != 0) {
    try {
      Worker(c, o);
    } catch (const std::exception& e) {
      std::cerr << "quadsmc: error: rank " << mpi.rank() << ": " << e.what() << "\n";
      mpi.Abort(1);
    }
    return {};
  }
  InstallStopHandlers();
  try {
    // Rank 0 alone writes, through the project's one staging mechanism (removed if this throws).
    io::StagedFolder staged(o.out_dir);
    SweepTotals t;
    {
      ResultSink sink(c, o, staged.path().string(), total);
      Coordinator(mpi, c, o, total, &sink);
      t = sink.Finish();
    }
    staged.Commit();
    return t;
  } catch (const std::exception& e) {
    std::cerr << "quadsmc: error: rank 0: " << e.what() << "\n";
    mpi.Abort(1);
  }
}

#endif

}  // namespace quadsmc::sweep
