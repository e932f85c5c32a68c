// The CUDA emulator's execution model, so that cuda/'s kernels run, unchanged, in a CPU-only
// test build (tests/cuda as test_cuda_emulated) and are checked against the CPU backend on
// every machine, GPU or not.
//
// A launch runs its blocks one after another on the calling thread. The threads of a block
// are fibers (Boost.Context) that the scheduler runs in turn until each reaches a
// synchronization point: __syncthreads(_count) waits for the whole block, a warp vote or
// shuffle for its warp's 32 lanes. A barrier is released only when every thread of its scope
// is waiting at it, so the CUDA rules are enforced, not assumed: a __syncthreads that some
// threads skip or exit before, a full-mask warp operation with exited or diverged lanes,
// or lanes of one warp in different operations stop the launch with an error naming the
// kernel, block and threads (cudaGetLastError then returns cudaErrorLaunchFailure). Between
// barriers the scheduler alternates its thread order (ascending, then descending), so a
// shared-memory read that lacks its barrier sees a value not yet written.
//
// What it cannot check: timing, occupancy, the GPU's memory model beyond the barriers (e.g. a
// race between two warps' plain stores), and float rounding that differs on the GPU
// (fused multiply-add contraction, the device's expf); the parity tolerances cover the last.
#pragma once

#include <cuda_runtime.h>

#include <cstdint>
#include <functional>

namespace rmgs::cuda::emulation {

// Runs body once for every thread of the grid, with threadIdx, blockIdx, blockDim and
// gridDim set. Never throws: a bad configuration or a broken CUDA rule becomes the runtime's
// last error, with a message for cudaGetErrorString.
void run_grid(const char* kernel, dim3 grid, dim3 block, const std::function<void()>& body);

// Called from kernel code (inside run_grid) only.
// __syncthreads_count: waits for every thread of the block; the number whose predicate is
// non-zero.
int block_barrier(int predicate);
enum class WarpOp : int { kShuffleDown, kBallot, kAny };
// Waits for every lane of the warp to call the same operation with the same full mask;
// shuffle-down: the value of lane + delta (own value past the warp's end); ballot: the
// lanes whose value is non-zero, as bits; any: ballot != 0.
std::uint64_t warp_op(WarpOp op, unsigned mask, std::uint64_t value, unsigned delta);

// kernel<<<grid, block>>>(args...) for the emulator (RMGS_LAUNCH in device.hpp): the
// arguments are passed by value to each thread, as the kernel's parameters are.
template <class Kernel>
struct Launch {
  const char* name;
  dim3 grid, block;
  Kernel* kernel;
  template <class... Args>
  void operator()(const Args&... args) const {
    run_grid(name, grid, block, [&] { kernel(args...); });
  }
};

}  // namespace rmgs::cuda::emulation
