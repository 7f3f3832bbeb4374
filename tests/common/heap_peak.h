// The heap a piece of code holds at its peak, counted by replacing the global
// allocation functions (include this header in one source file of a test
// binary only: it defines them). Bytes are the allocator's usable sizes, so
// the count is the same on any machine speed or load: a memory bound judged
// by it never depends on the clock, unlike a peak RSS sampled by the system.
#pragma once

#include <malloc.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace quadsmc::test {

struct HeapCounters {
  std::atomic<std::size_t> live{0};
  std::atomic<std::size_t> peak{0};
};

inline HeapCounters& Heap() {
  static HeapCounters counters;
  return counters;
}

/// The most heap bytes held at once while `run` ran, above what was held when
/// it started.
template <typename Run>
std::size_t PeakHeapBytesOf(Run&& run) {
  HeapCounters& h = Heap();
  const std::size_t start = h.live.load();
  h.peak.store(start);
  run();
  return h.peak.load() - start;
}

}  // namespace quadsmc::test

// They pair malloc with free; GCC 12 at -O1 (the sanitizer build) inlines them into gtest's
// `new TestClass` and then reports a mismatched new/delete that is not there.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  auto& h = quadsmc::test::Heap();
  const std::size_t now = h.live.fetch_add(malloc_usable_size(p)) + malloc_usable_size(p);
  std::size_t peak = h.peak.load();
  while (now > peak && !h.peak.compare_exchange_weak(peak, now)) {
  }
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept {
  if (p == nullptr) return;
  quadsmc::test::Heap().live.fetch_sub(malloc_usable_size(p));
  std::free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }
