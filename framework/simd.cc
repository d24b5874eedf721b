#include "framework/simd.h"

#include <atomic>

namespace pemcal {
namespace simd {
namespace {

bool DetectAvx2() {
#if PEMCAL_HAVE_AVX2_TWIN
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

std::atomic<bool>& EnabledFlag() {
  static std::atomic<bool> enabled(Avx2Available());
  return enabled;
}

}  // namespace

bool Avx2Available() {
  static const bool available = DetectAvx2();
  return available;
}

bool Avx2Enabled() { return EnabledFlag().load(std::memory_order_relaxed); }

bool SetAvx2Enabled(bool on) {
  EnabledFlag().store(on && Avx2Available(), std::memory_order_relaxed);
  return Avx2Enabled();
}

int MaxLanesPerPass() { return Avx2Enabled() ? 36 : 16; }

}  // namespace simd
}  // namespace pemcal
