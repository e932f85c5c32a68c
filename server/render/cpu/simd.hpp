// Internal to the CPU rasterizer: the vectors of the float pixel kernels (GCC vector
// extensions) and the two instruction sets they are built for, chosen at run time
// (simd_level.hpp): AVX2 (8 lanes) and AVX-512 (16 lanes).
//
// How the kernels are built: a pass's kernel lives in a .inl file, and the pass's source
// compiles it through simd_targets.inl once per instruction set, each time inside its own
// namespace under `#pragma GCC target`, after simd_ops.inl (the vector helpers, written
// once for any lane count). Everything a kernel calls is therefore compiled for that
// target and always inlined, so no vector crosses a call boundary (no ABI dependence on
// the target) and nothing outside the kernels (std, TBB) is compiled with instructions
// the CPU may lack.
// (A template instantiated from a target function is not enough: GCC lowers its vector
// code for the default target first.) The kernels' sources are compiled with FP
// contraction (a*b+c becomes one FMA), so their float results differ from the portable
// path's in the last bits (all are within the tests' bounds).
#pragma once

#include <cstdint>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "render/cpu/simd_level.hpp"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"  // vectors never cross a call (see above)
#endif

namespace rmgs::render::cpu::detail::simd {

typedef float f8 __attribute__((vector_size(32)));
typedef std::int32_t i8 __attribute__((vector_size(32)));
typedef float f16 __attribute__((vector_size(64)));
typedef std::int32_t i16 __attribute__((vector_size(64)));

#define RMGS_SIMD_INLINE inline __attribute__((always_inline))
// For lambdas inside the kernels: vector arguments must not cross a real call.
#define RMGS_SIMD_LAMBDA __attribute__((always_inline))

// Runs kernel(tile, scratch) for every tile in parallel, each thread with its own Scratch.
template <class Scratch, class Kernel>
void for_tiles(int tiles, Kernel&& kernel) {
  tbb::enumerable_thread_specific<Scratch> scratch;
  // Runs of 4 tiles per task: a tile is ~10 µs of work, too little to schedule alone.
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 4), [&](const tbb::blocked_range<int>& r) {
    Scratch& sc = scratch.local();
    for (int tile = r.begin(); tile != r.end(); ++tile)
      kernel(tile, sc);
  });
}

// Runs, for every tile, the kernel of `level`: wide(tile, scratch) for AVX-512,
// narrow(tile, scratch) for AVX2. Returns false (nothing ran) for the portable level.
template <class Scratch, class Wide, class Narrow>
bool for_tiles_at(SimdLevel level, int tiles, Wide&& wide, Narrow&& narrow) {
  if (level == SimdLevel::kAvx512)
    for_tiles<Scratch>(tiles, wide);
  else if (level == SimdLevel::kAvx2)
    for_tiles<Scratch>(tiles, narrow);
  return level != SimdLevel::kPortable;
}

// The instruction sets the kernels are built for: x86 with GCC (#pragma GCC target).
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__) && !defined(__clang__)
#define RMGS_RASTER_X86 1
#endif

}  // namespace rmgs::render::cpu::detail::simd
