// Run-time choice between two builds of a hot loop: baseline x86-64 (SSE2)
// and AVX2. The AVX2 build is the same source compiled with the `target`
// attribute; without FMA (the attribute does not enable it, and the project
// compiles in ISO mode, which does not contract a * b + c) every operation is
// the same IEEE operation in the same order, only encoded with VEX (three
// operands, no register copies) and, where the compiler vectorises a loop,
// on four lanes instead of two. The results are therefore the same bit for bit
// on every CPU (tests/core/cpu_dispatch_test.cc checks it on every built-in
// scenario); only the instruction count changes.
//
// QUADSMC_AVX2_CLONE marks a function as the AVX2 build of a hot loop. It also
// flattens it (every call inside is inlined into it), so that no out-of-line
// copy of a header function is ever compiled for AVX2: a call the compiler
// cannot inline goes to the ordinary baseline function.
#pragma once

#include <atomic>

#if defined(__x86_64__) && defined(__GNUC__)
#define QUADSMC_HAS_AVX2_CLONES 1
#define QUADSMC_AVX2_CLONE [[gnu::target("avx2"), gnu::flatten]]
#else
#define QUADSMC_HAS_AVX2_CLONES 0
#define QUADSMC_AVX2_CLONE
#endif

namespace quadsmc {

namespace cpu_dispatch_detail {
bool CpuHasAvx2();
extern std::atomic<bool> avx2_allowed;
}  // namespace cpu_dispatch_detail

/// True where the CPU has AVX2 and SetAvx2Allowed(false) has not been called.
/// Inline: the laws ask once per call, which must cost next to nothing.
inline bool UseAvx2() {
  static const bool has_avx2 = cpu_dispatch_detail::CpuHasAvx2();
  return has_avx2 && cpu_dispatch_detail::avx2_allowed.load(std::memory_order_relaxed);
}

/// false makes every hot loop take its baseline build (for tests and for
/// measuring both builds on one machine); true (the default) restores the
/// choice by CPU. Results do not depend on it.
void SetAvx2Allowed(bool allowed);

}  // namespace quadsmc
