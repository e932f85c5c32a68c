#include "core/allocator_tuning.hpp"

#include <cstdlib>  // defines __GLIBC__ on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace rmgs::core {

void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum on 64-bit
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  // Grow the heap in large steps: each brk() extension is otherwise just the request, and
  // the fresh pages fault again after every trim or arena shrink.
  mallopt(M_TOP_PAD, 256 << 20);
#endif
}

}  // namespace rmgs::core
