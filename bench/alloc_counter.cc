#include "bench/alloc_counter.h"

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <new>

namespace {

std::atomic<long> g_allocations{0};
std::atomic<long> g_live{0};
std::atomic<long> g_peak{0};

// Block sizes come from malloc_usable_size on both sides, so that the
// accounting balances without storing the requested size anywhere.
void NoteAllocation(void* p) {
  const long size = static_cast<long>(malloc_usable_size(p));
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const long live = g_live.fetch_add(size, std::memory_order_relaxed) + size;
  long peak = g_peak.load(std::memory_order_relaxed);
  while (live > peak && !g_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
}

void NoteRelease(void* p) {
  g_live.fetch_sub(static_cast<long>(malloc_usable_size(p)), std::memory_order_relaxed);
}

void* Allocate(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (p) NoteAllocation(p);
  return p;
}

void* AllocateAligned(std::size_t n, std::align_val_t al) {
  const std::size_t a = static_cast<std::size_t>(al);
  // aligned_alloc wants a size that is a multiple of the alignment.
  const std::size_t size = ((n ? n : 1) + a - 1) / a * a;
  void* p = std::aligned_alloc(a, size);
  if (p) NoteAllocation(p);
  return p;
}

void Release(void* p) {
  if (!p) return;
  NoteRelease(p);
  std::free(p);
}

}  // namespace

void* operator new(std::size_t n) {
  void* p = Allocate(n);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) {
  void* p = Allocate(n);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return Allocate(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return Allocate(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  void* p = AllocateAligned(n, a);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n, std::align_val_t a) {
  void* p = AllocateAligned(n, a);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return AllocateAligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return AllocateAligned(n, a);
}

void operator delete(void* p) noexcept { Release(p); }
void operator delete[](void* p) noexcept { Release(p); }
void operator delete(void* p, std::size_t) noexcept { Release(p); }
void operator delete[](void* p, std::size_t) noexcept { Release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { Release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { Release(p); }
void operator delete(void* p, std::align_val_t) noexcept { Release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { Release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { Release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { Release(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { Release(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { Release(p); }

namespace pemcal {
namespace bench {

void HeapMeter::Start() {
  allocations_at_start_ = g_allocations.load(std::memory_order_relaxed);
  live_at_start_ = g_live.load(std::memory_order_relaxed);
  g_peak.store(live_at_start_, std::memory_order_relaxed);
}

HeapUse HeapMeter::Stop() const {
  HeapUse use;
  use.allocations = g_allocations.load(std::memory_order_relaxed) - allocations_at_start_;
  use.peak_bytes = g_peak.load(std::memory_order_relaxed) - live_at_start_;
  return use;
}

}  // namespace bench
}  // namespace pemcal
