#include "quadsmc/core/cpu_dispatch.h"

namespace quadsmc {
namespace cpu_dispatch_detail {

std::atomic<bool> avx2_allowed{true};

bool CpuHasAvx2() {
#if QUADSMC_HAS_AVX2_CLONES
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

}  // namespace cpu_dispatch_detail

void SetAvx2Allowed(bool allowed) { cpu_dispatch_detail::avx2_allowed.store(allowed, std::memory_order_relaxed); }

}  // namespace quadsmc
