#include "quadsmc/sweep/mpi_run_exchange.h"

#include <cstring>
#include <stdexcept>
#include <type_traits>

#ifdef QUADSMC_HAVE_MPI
#include <mpi.h>
#endif

namespace quadsmc::sweep {

namespace {

// The metrics are plain doubles, so their bytes are the values on every rank
// of one build (ranks of one job run the same binary).
static_assert(std::is_trivially_copyable_v<RunMetrics>);

// resize + memcpy rather than insert: GCC 12 -O2 reports a false
// -Wstringop-overflow on vector<char>::insert of a range.
void PutBytes(std::vector<char>* out, const void* p, std::size_t n) {
  if (n == 0) return;
  const std::size_t at = out->size();
  out->resize(at + n);
  std::memcpy(out->data() + at, p, n);
}

template <class T>
void Put(std::vector<char>* out, const T& v) {
  PutBytes(out, &v, sizeof(T));
}

template <class T>
T Get(const std::vector<char>& in, std::size_t* offset) {
  if (*offset + sizeof(T) > in.size()) throw std::runtime_error("MPI run exchange: truncated result message");
  T v;
  std::memcpy(&v, in.data() + *offset, sizeof(T));
  *offset += sizeof(T);
  return v;
}

}  // namespace

std::vector<char> PackRunResult(const SimulationResult& r) {
  std::vector<char> out;
  Put(&out, static_cast<std::uint8_t>(r.diverged ? 1 : 0));
  Put(&out, r.diverged_at_s);
  Put(&out, r.planned_duration_s);
  Put(&out, r.metrics);
  Put(&out, static_cast<std::uint64_t>(r.divergence_reason.size()));
  PutBytes(&out, r.divergence_reason.data(), r.divergence_reason.size());
  return out;
}

SimulationResult UnpackRunResult(const std::vector<char>& in, std::size_t* offset) {
  SimulationResult r;
  r.diverged = Get<std::uint8_t>(in, offset) != 0;
  r.diverged_at_s = Get<double>(in, offset);
  r.planned_duration_s = Get<double>(in, offset);
  r.metrics = Get<RunMetrics>(in, offset);
  const auto n = Get<std::uint64_t>(in, offset);
  if (*offset + n > in.size()) throw std::runtime_error("MPI run exchange: truncated divergence reason");
  r.divergence_reason.assign(in.data() + *offset, n);
  *offset += n;
  return r;
}

#ifndef QUADSMC_HAVE_MPI

void MpiRunExchange::AllGather(std::vector<SimulationResult>*, const std::vector<int>&) const {
  if (mpi_.size() > 1) throw std::logic_error("MPI run exchange without MPI support");
}

#else

void MpiRunExchange::AllGather(std::vector<SimulationResult>* results, const std::vector<int>& owner) const {
  const int size = mpi_.size(), rank = mpi_.rank();
  if (size <= 1) return;
  // This rank's runs (owner[i] == rank), in index order.
  std::vector<char> mine;
  for (std::size_t i = 0; i < results->size(); ++i) {
    if (owner[i] != rank) continue;
    const std::vector<char> one = PackRunResult((*results)[i]);
    PutBytes(&mine, one.data(), one.size());
  }
  int my_count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
  MPI_Allgather(&my_count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int k = 0; k < size; ++k) {
    displs[static_cast<std::size_t>(k)] = total;
    total += counts[static_cast<std::size_t>(k)];
  }
  std::vector<char> all(static_cast<std::size_t>(total));
  MPI_Allgatherv(mine.data(), my_count, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, MPI_COMM_WORLD);
  for (int k = 0; k < size; ++k) {
    if (k == rank) continue;
    std::size_t offset = static_cast<std::size_t>(displs[static_cast<std::size_t>(k)]);
    for (std::size_t i = 0; i < results->size(); ++i) {
      if (owner[i] == k) (*results)[i] = UnpackRunResult(all, &offset);
    }
  }
}

#endif

}  // namespace quadsmc::sweep
