// Internal to the CPU rasterizer: 8-lane float vectors (GCC vector extensions) for the
// float compositing loops, one AVX2 register per vector. The helpers are built for
// AVX2 + FMA and always inlined into the kernels (functions with RMGS_AVX2_TARGET), so no
// vector crosses a call boundary (no ABI dependence on the target). The kernels' sources
// are compiled with FP contraction, so a*b+c becomes one FMA there: the float results
// differ from the portable path's in the last bits (both are within the tests' bounds).
#pragma once

#include <cstdint>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"  // vectors never cross a call (always_inline)
#endif

namespace rmgs::render::cpu::detail::simd {

// Whether the AVX2 + FMA builds of the pixel kernels may run here (checked once, at run
// time, so the binary stays portable). Kernels exist only where RMGS_RASTER_AVX2 is defined.
#if defined(__x86_64__) || defined(__i386__)
#define RMGS_RASTER_AVX2 1
#define RMGS_AVX2_TARGET gnu::target("avx2,fma")
inline bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#endif

// Runs kernel(tile, scratch) for every tile in parallel, each thread with its own Scratch,
// when the AVX2 kernels may run; returns false otherwise (the caller runs its portable
// loop). `kernel` must call a [[RMGS_AVX2_TARGET]] function.
template <class Scratch, class Kernel>
bool for_tiles_avx2([[maybe_unused]] int tiles, [[maybe_unused]] Kernel&& kernel) {
#ifdef RMGS_RASTER_AVX2
  if (!cpu_has_avx2()) return false;
  tbb::enumerable_thread_specific<Scratch> scratch;
  // Runs of 4 tiles per task: a tile is ~10 µs of work, too little to schedule alone.
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 4), [&](const tbb::blocked_range<int>& r) {
    Scratch& sc = scratch.local();
    for (int tile = r.begin(); tile != r.end(); ++tile)
      kernel(tile, sc);
  });
  return true;
#else
  return false;
#endif
}

typedef float v8f __attribute__((vector_size(32)));
typedef std::int32_t v8i __attribute__((vector_size(32)));

#define RMGS_SIMD_INLINE inline __attribute__((always_inline, target("avx2,fma")))

RMGS_SIMD_INLINE v8f load8(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
RMGS_SIMD_INLINE void store8(float* p, v8f v) {
  std::memcpy(p, &v, sizeof v);
}
RMGS_SIMD_INLINE v8i load8i(const std::int32_t* p) {
  v8i v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
RMGS_SIMD_INLINE void store8i(std::int32_t* p, v8i v) {
  std::memcpy(p, &v, sizeof v);
}

RMGS_SIMD_INLINE v8f splat8(float x) {
  return v8f{x, x, x, x, x, x, x, x};
}
RMGS_SIMD_INLINE v8i splat8i(std::int32_t x) {
  return v8i{x, x, x, x, x, x, x, x};
}
RMGS_SIMD_INLINE v8f iota8() {
  return v8f{0, 1, 2, 3, 4, 5, 6, 7};
}
RMGS_SIMD_INLINE v8i iota8i() {
  return v8i{0, 1, 2, 3, 4, 5, 6, 7};
}

// Lane-wise m ? a : b with m a comparison result (all ones or zero per lane).
RMGS_SIMD_INLINE v8f sel(v8i m, v8f a, v8f b) {
  return m ? a : b;
}
RMGS_SIMD_INLINE v8i seli(v8i m, v8i a, v8i b) {
  return m ? a : b;
}
RMGS_SIMD_INLINE v8f and_zero(v8i m, v8f a) {
  return m ? a : splat8(0.f);
}

RMGS_SIMD_INLINE bool any(v8i m) {
  const __m256i v = reinterpret_cast<__m256i>(m);
  return !_mm256_testz_si256(v, v);
}

// Lanes set in m (each -1 or 0), as a count.
RMGS_SIMD_INLINE int count(v8i m) {
  return __builtin_popcount(_mm256_movemask_ps(reinterpret_cast<__m256>(m)));
}

// Lane sum in a fixed order (pairwise), the same on every code path.
RMGS_SIMD_INLINE float hsum(v8f v) {
  return ((v[0] + v[4]) + (v[2] + v[6])) + ((v[1] + v[5]) + (v[3] + v[7]));
}

// Lane-wise detail::exp_fast(float): the same polynomial (evaluated with FMAs here).
RMGS_SIMD_INLINE v8f exp8(v8f x) {
  x = sel(x < splat8(-87.f), splat8(-87.f), sel(x > splat8(88.f), splat8(88.f), x));
  const v8f n = (x * 1.44269504f + 12582912.f) - 12582912.f;
  const v8f r = (x - n * 0.693359375f) + n * 2.12194440e-4f;
  v8f p = splat8(1.f / 720.f);
  p = p * r + 1.f / 120.f;
  p = p * r + 1.f / 24.f;
  p = p * r + 1.f / 6.f;
  p = p * r + 0.5f;
  p = p * r + 1.f;
  p = p * r + 1.f;
  const v8i bits = (__builtin_convertvector(n, v8i) + 127) << 23;
  v8f scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

}  // namespace rmgs::render::cpu::detail::simd
