// Internal to the CPU rasterizer: compiles the vector kernels named by RMGS_SIMD_KERNELS
// (and RMGS_SIMD_KERNELS_2 when defined; each a quoted include path) once per instruction
// set, each time in its own namespace (avx2, avx512) under `#pragma GCC target` and after
// the helpers of simd_ops.inl; simd.hpp says why. Included by a pass's source where its
// kernels belong. No include guard: once per pass.
#ifdef RMGS_RASTER_X86

#pragma GCC push_options
#pragma GCC target("avx2,fma,popcnt")
namespace avx2 {
using F = detail::simd::f8;
using I = detail::simd::i8;
constexpr int kLanes = 8;
#define RMGS_SIMD_WIDE 0
#include "render/cpu/simd_ops.inl"
// The kernels, after the helpers they use.
#include RMGS_SIMD_KERNELS
#ifdef RMGS_SIMD_KERNELS_2
#include RMGS_SIMD_KERNELS_2
#endif
#undef RMGS_SIMD_WIDE
}  // namespace avx2
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq,avx512bw,avx512vl,avx2,fma,popcnt")
namespace avx512 {
using F = detail::simd::f16;
using I = detail::simd::i16;
constexpr int kLanes = 16;
#define RMGS_SIMD_WIDE 1
#include "render/cpu/simd_ops.inl"
// The kernels, after the helpers they use.
#include RMGS_SIMD_KERNELS
#ifdef RMGS_SIMD_KERNELS_2
#include RMGS_SIMD_KERNELS_2
#endif
#undef RMGS_SIMD_WIDE
}  // namespace avx512
#pragma GCC pop_options

#endif
