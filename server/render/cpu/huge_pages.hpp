// Internal to the CPU rasterizer: large scratch and output buffers backed by transparent
// huge pages where the kernel offers them on request (THP "madvise" mode). Each pass
// writes tens of MB of fresh memory; with 4 KiB pages its page faults cost as much as
// the arithmetic (notably under virtualization). Only a placement hint: contents and
// results are unaffected, and elsewhere (or if refused) these are plain allocations.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace rmgs::render::cpu::detail {

constexpr std::size_t kHugePage = std::size_t(2) << 20;

// Asks for huge pages on the whole 2 MiB pages inside [p, p + bytes), not yet touched.
inline void advise_huge(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes < 2 * kHugePage) return;
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHugePage - 1);
  if (e > b) (void)madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

// Gives `v` capacity for n elements in fresh, huge-page-advised memory when it lacks it.
// Drops v's contents in that case: only for vectors about to be overwritten.
template <class V>
void reserve_huge(V& v, std::size_t n) {
  if (v.capacity() >= n) return;
  V fresh;
  fresh.reserve(n);
  advise_huge(fresh.data(), n * sizeof(typename V::value_type));
  v.swap(fresh);
}

}  // namespace rmgs::render::cpu::detail
