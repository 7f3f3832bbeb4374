#include "quadsmc/core/cpu_dispatch.h"

#include <atomic>

namespace quadsmc {
namespace {

std::atomic<bool> g_avx2_allowed{true};

bool CpuHasAvx2() {
#if QUADSMC_HAS_AVX2_CLONES
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

}  // namespace

bool UseAvx2() {
  static const bool has_avx2 = CpuHasAvx2();
  return has_avx2 && g_avx2_allowed.load(std::memory_order_relaxed);
}

void SetAvx2Allowed(bool allowed) { g_avx2_allowed.store(allowed, std::memory_order_relaxed); }

}  // namespace quadsmc
