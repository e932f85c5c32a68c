// The CUDA device language for the emulator (grid.hpp): what nvcc provides implicitly to a
// .cu file: the qualifiers, threadIdx & co, the warp and block intrinsics the kernels use,
// atomics, and RMGS_LAUNCH for kernel<<<grid, block>>>. The emulated build includes this
// before each .cu file (a generated wrapper). Only kernel translation units may include it
// (those wrappers, tests/cuda_emulation): like the device language, it puts names such as
// min() in the global namespace.
#pragma once

#include <cuda_runtime.h>
#include <math.h>  // expf & co in the global namespace, as in device code

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "cuda/emulation/grid.hpp"

#define __global__
#define __device__
// A block's threads share the kernel's statics: blocks run one at a time (grid.hpp).
#define __shared__ static
#define __launch_bounds__(...)

#define RMGS_LAUNCH(kernel, grid, block)                                                       \
  (::rmgs::cuda::emulation::Launch<std::remove_reference_t<decltype(kernel)>>{#kernel, (grid), \
                                                                              (block), &(kernel)})

// Set by the scheduler before it resumes a thread (grid.cpp).
extern uint3 threadIdx;
extern uint3 blockIdx;
extern dim3 blockDim;
extern dim3 gridDim;

inline int min(int a, int b) {
  return a < b ? a : b;
}

inline unsigned __float_as_uint(float f) {
  unsigned u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}
inline int __popc(unsigned v) {
  return __builtin_popcount(v);
}

namespace rmgs::cuda::emulation {
// A barrier is a point where other threads run: the compiler must not keep memory values
// (shared statics included) in registers across it.
inline int fenced_block_barrier(int predicate) {
  asm volatile("" ::: "memory");
  const int n = block_barrier(predicate != 0);
  asm volatile("" ::: "memory");
  return n;
}
inline std::uint64_t fenced_warp_op(WarpOp op, unsigned mask, std::uint64_t value, unsigned delta) {
  asm volatile("" ::: "memory");
  const std::uint64_t r = warp_op(op, mask, value, delta);
  asm volatile("" ::: "memory");
  return r;
}
}  // namespace rmgs::cuda::emulation

inline int __syncthreads_count(int predicate) {
  return ::rmgs::cuda::emulation::fenced_block_barrier(predicate);
}
inline void __syncthreads() {
  ::rmgs::cuda::emulation::fenced_block_barrier(0);
}
inline unsigned __ballot_sync(unsigned mask, int predicate) {
  using ::rmgs::cuda::emulation::WarpOp;
  return unsigned(
      ::rmgs::cuda::emulation::fenced_warp_op(WarpOp::kBallot, mask, predicate != 0, 0));
}
inline int __any_sync(unsigned mask, int predicate) {
  using ::rmgs::cuda::emulation::WarpOp;
  return int(::rmgs::cuda::emulation::fenced_warp_op(WarpOp::kAny, mask, predicate != 0, 0));
}
template <class T>
T __shfl_down_sync(unsigned mask, T value, unsigned delta) {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) <= 8, "a register-sized value");
  using ::rmgs::cuda::emulation::WarpOp;
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof(T));
  bits = ::rmgs::cuda::emulation::fenced_warp_op(WarpOp::kShuffleDown, mask, bits, delta);
  T out;
  std::memcpy(&out, &bits, sizeof(T));
  return out;
}

// Atomics: one thread runs at a time and none is preempted inside these, so a plain
// read-modify-write is atomic here.
template <class T>
T atomicAdd(T* address, T value) {
  static_assert(std::is_arithmetic_v<T>);
  const T old = *address;
  *address = old + value;
  return old;
}
inline int atomicMax(int* address, int value) {
  const int old = *address;
  if (value > old) *address = value;
  return old;
}
