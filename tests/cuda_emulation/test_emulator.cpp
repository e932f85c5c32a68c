// The CPU emulation of CUDA (cuda/emulation) on its own: that its intrinsics compute what
// CUDA's do, and that it REFUSES what CUDA leaves undefined (a barrier some threads skip,
// a warp operation with exited lanes, a kernel or host access outside device memory, too
// little CUB temp storage), since test_cuda_emulated's verdicts rest on both.
// This file is a kernel translation unit, as the generated wrappers of cuda/*.cu are.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "cub/cub.cuh"
#include "cuda/device_buffer.hpp"
#include "cuda/device_query.hpp"
#include "cuda/emulation/device.hpp"

namespace {

using rmgs::cuda::DeviceBuffer;

// The last error and its message, cleared.
std::pair<cudaError_t, std::string> last_error() {
  const cudaError_t e = cudaGetLastError();
  return {e, e == cudaSuccess ? std::string() : std::string(cudaGetErrorString(e))};
}

// Per thread of a 2D block: its linear index, its warp's sum of it (shuffle-down tree), the
// ballot of odd lanes, any(lane == 5), and the block's count of threads with x == 0.
__global__ void intrinsics_kernel(int* out) {
  const unsigned t = threadIdx.y * blockDim.x + threadIdx.x;
  const unsigned g = blockIdx.x * blockDim.x * blockDim.y + t;
  int sum = int(t);
  for (int off = 16; off > 0; off >>= 1)
    sum += __shfl_down_sync(0xffffffffu, sum, off);
  const unsigned odd = __ballot_sync(0xffffffffu, (t & 1u) == 1u);
  const int any5 = __any_sync(0xffffffffu, (t & 31u) == 5u);
  const int count = __syncthreads_count(threadIdx.x == 0);
  out[5 * g] = int(t);
  out[5 * g + 1] = sum;
  out[5 * g + 2] = int(odd);
  out[5 * g + 3] = any5;
  out[5 * g + 4] = count;
}

TEST(CudaEmulation, IntrinsicsComputeWhatCudaDefines) {
  const dim3 block(8, 16);  // 128 threads, 4 warps
  DeviceBuffer<int> out(2 * 128 * 5);
  RMGS_LAUNCH(intrinsics_kernel, 2, block)(out.data());
  ASSERT_EQ(last_error().first, cudaSuccess);
  const std::vector<int> v = out.to_host();
  // The shuffle-down tree on the host: a lane whose source is past the warp's end adds its
  // own value (CUDA returns the caller's value there).
  std::vector<int> tree(128);
  for (int w0 = 0; w0 < 128; w0 += 32) {
    int s[32];
    for (int l = 0; l < 32; ++l)
      s[l] = w0 + l;
    for (int off = 16; off > 0; off >>= 1) {
      int next[32];
      for (int l = 0; l < 32; ++l)
        next[l] = s[l] + (l + off < 32 ? s[l + off] : s[l]);
      std::copy(next, next + 32, s);
    }
    std::copy(s, s + 32, tree.begin() + w0);
  }
  for (int g = 0; g < 256; ++g) {
    const int t = g % 128;
    ASSERT_EQ(v[5 * g], t) << "threadIdx of thread " << g;
    EXPECT_EQ(v[5 * g + 1], tree[t]) << g;
    if (t % 32 == 0) {
      EXPECT_EQ(v[5 * g + 1], 32 * t + 31 * 32 / 2) << "warp sum in lane 0";
    }
    EXPECT_EQ(unsigned(v[5 * g + 2]), 0xaaaaaaaau) << g;
    EXPECT_EQ(v[5 * g + 3], 1) << g;
    EXPECT_EQ(v[5 * g + 4], 16) << g;  // one thread per row has x == 0
  }
}

// Each thread writes its slot of a shared array, then reads its neighbour's.
template <bool kBarrier>
__global__ void neighbour_kernel(int* out) {
  __shared__ int s[64];
  s[threadIdx.x] = int(1000 * blockIdx.x + threadIdx.x);
  if (kBarrier) __syncthreads();
  out[blockIdx.x * 64 + threadIdx.x] = s[(threadIdx.x + 1) % 64];
}

TEST(CudaEmulation, SharedMemoryIsPerBlockAndAMissingBarrierShows) {
  DeviceBuffer<int> out(3 * 64);
  RMGS_LAUNCH(neighbour_kernel<true>, 3, 64)(out.data());
  ASSERT_EQ(last_error().first, cudaSuccess);
  const std::vector<int> good = out.to_host();
  for (int b = 0; b < 3; ++b)
    for (int t = 0; t < 64; ++t)
      ASSERT_EQ(good[b * 64 + t], 1000 * b + (t + 1) % 64);
  RMGS_LAUNCH(neighbour_kernel<false>, 3, 64)(out.data());
  ASSERT_EQ(last_error().first, cudaSuccess);
  const std::vector<int> racy = out.to_host();
  EXPECT_NE(racy, good) << "reads before the writers ran must see stale values";
}

__global__ void divergent_barrier_kernel(int* out) {
  if (threadIdx.x < 40) __syncthreads();
  out[threadIdx.x] = 1;
}
__global__ void exited_lanes_kernel(int* out) {
  if (threadIdx.x % 32 >= 30) return;
  out[threadIdx.x] = __any_sync(0xffffffffu, 1);
}
__global__ void partial_mask_kernel(int* out) {
  out[threadIdx.x] = int(__ballot_sync(0x0000ffffu, 1));
}
__global__ void mixed_ops_kernel(int* out) {
  if (threadIdx.x == 3)
    out[0] = int(__ballot_sync(0xffffffffu, 1));
  else
    out[threadIdx.x] = __any_sync(0xffffffffu, 1);
}

TEST(CudaEmulation, BrokenSynchronizationIsALaunchFailureNamingTheThreads) {
  DeviceBuffer<int> out(64);
  RMGS_LAUNCH(divergent_barrier_kernel, 1, 64)(out.data());
  auto [e, why] = last_error();
  EXPECT_EQ(e, cudaErrorLaunchFailure);
  EXPECT_NE(why.find("divergent_barrier_kernel"), std::string::npos) << why;
  EXPECT_NE(why.find("threads 0-39 wait at __syncthreads"), std::string::npos) << why;
  EXPECT_NE(why.find("threads 40-63 have exited"), std::string::npos) << why;

  RMGS_LAUNCH(exited_lanes_kernel, 1, 64)(out.data());
  std::tie(e, why) = last_error();
  EXPECT_EQ(e, cudaErrorLaunchFailure);
  EXPECT_NE(why.find("wait at a warp operation"), std::string::npos) << why;
  EXPECT_NE(why.find("30-31, 62-63 have exited"), std::string::npos) << why;

  RMGS_LAUNCH(partial_mask_kernel, 1, 32)(out.data());
  std::tie(e, why) = last_error();
  EXPECT_EQ(e, cudaErrorLaunchFailure);
  EXPECT_NE(why.find("mask 0x0000ffff"), std::string::npos) << why;

  RMGS_LAUNCH(mixed_ops_kernel, 1, 32)(out.data());
  std::tie(e, why) = last_error();
  EXPECT_EQ(e, cudaErrorLaunchFailure);
  EXPECT_NE(why.find("lane 3 at __ballot_sync"), std::string::npos) << why;

  // The error was cleared by cudaGetLastError; a correct launch works again.
  RMGS_LAUNCH(neighbour_kernel<true>, 1, 64)(out.data());
  EXPECT_EQ(last_error().first, cudaSuccess);
}

__global__ void fill_kernel(float* p, std::size_t n, float v) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n) p[i] = v;
}

TEST(CudaEmulation, LaunchConfigurationIsChecked) {
  DeviceBuffer<float> buf(8);
  RMGS_LAUNCH(fill_kernel, 0, 256)(buf.data(), buf.size(), 1.f);  // CUDA rejects empty grids
  EXPECT_EQ(last_error().first, cudaErrorInvalidConfiguration);
  RMGS_LAUNCH(fill_kernel, 1, 2048)(buf.data(), buf.size(), 1.f);
  EXPECT_EQ(last_error().first, cudaErrorInvalidConfiguration);
  RMGS_LAUNCH(fill_kernel, 1, dim3(32, 1, 65))(buf.data(), buf.size(), 1.f);
  EXPECT_EQ(last_error().first, cudaErrorInvalidConfiguration);
  RMGS_LAUNCH(fill_kernel, 1, 256)(buf.data(), buf.size(), 2.f);
  EXPECT_EQ(last_error().first, cudaSuccess);
  for (float v : buf.to_host())
    EXPECT_EQ(v, 2.f);
}

TEST(CudaEmulation, CopiesAndFreesAreChecked) {
  DeviceBuffer<float> buf(10);
  for (float v : buf.to_host())  // undefined contents read as NaN, never as a plausible 0
    EXPECT_TRUE(std::isnan(v));
  std::vector<float> host(20, 1.f);
  EXPECT_EQ(cudaMemcpy(buf.data(), host.data(), 11 * sizeof(float), cudaMemcpyHostToDevice),
            cudaErrorInvalidValue);
  EXPECT_NE(std::string(cudaGetErrorString(cudaGetLastError())).find("past its allocation"),
            std::string::npos);
  EXPECT_EQ(cudaMemcpy(host.data(), host.data() + 10, 4, cudaMemcpyDeviceToHost),
            cudaErrorInvalidValue);  // the source is not device memory
  EXPECT_EQ(cudaMemcpy(buf.data() + 2, host.data(), 8 * sizeof(float), cudaMemcpyHostToDevice),
            cudaSuccess);
  EXPECT_EQ(cudaMemset(buf.data() + 5, 0, 6 * sizeof(float)), cudaErrorInvalidValue);
  EXPECT_EQ(cudaFree(buf.data() + 1), cudaErrorInvalidValue);  // not an allocation's start
  cudaGetLastError();
}

__global__ void overrun_kernel(float* p, std::size_t n) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i <= n) p[i] = 1.f;  // one past the end
}

TEST(CudaEmulationDeathTest, KernelOverrunAndHostDereferenceAreReported) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        DeviceBuffer<float> buf(64);  // a multiple of 16 bytes: the guard page follows directly
        RMGS_LAUNCH(overrun_kernel, 1, 128)(buf.data(), buf.size());
      },
      "invalid memory access .* in kernel overrun_kernel, block \\(0, 0, 0\\), thread \\(64, 0, "
      "0\\)");
  EXPECT_DEATH(
      {
        DeviceBuffer<float> buf(4);
        volatile float x = buf.data()[0];
        (void)x;
      },
      "host code \\(a device pointer dereferenced outside a kernel");
}

TEST(CudaEmulation, CubSortIsStableOnItsBitRangeAndScansSum) {
  const int n = 5000;
  std::mt19937 rng(3);
  std::vector<std::uint64_t> keys(n);
  std::vector<std::uint32_t> vals(n);
  for (int i = 0; i < n; ++i) {
    keys[i] = (std::uint64_t(rng() % 7) << 40) | (std::uint64_t(rng() % 50) << 8) | (rng() & 0xff);
    vals[i] = std::uint32_t(i);
  }
  DeviceBuffer<std::uint64_t> k_in(n), k_out(n);
  DeviceBuffer<std::uint32_t> v_in(n), v_out(n);
  k_in.upload(keys);
  v_in.upload(vals);
  std::size_t bytes = 0;
  ASSERT_EQ(cub::DeviceRadixSort::SortPairs(nullptr, bytes, k_in.data(), k_out.data(), v_in.data(),
                                            v_out.data(), n, 8, 40),
            cudaSuccess);
  DeviceBuffer<unsigned char> temp(bytes);
  ASSERT_EQ(cub::DeviceRadixSort::SortPairs(temp.data(), bytes, k_in.data(), k_out.data(),
                                            v_in.data(), v_out.data(), n, 8, 40),
            cudaSuccess);
  // Only bits [8, 40) order; ties (here many) keep the input order.
  std::vector<std::uint32_t> expect(vals);
  std::stable_sort(expect.begin(), expect.end(), [&](std::uint32_t a, std::uint32_t b) {
    return (keys[a] >> 8 & 0xffffffffu) < (keys[b] >> 8 & 0xffffffffu);
  });
  EXPECT_EQ(v_out.to_host(), expect);
  const std::vector<std::uint64_t> sorted = k_out.to_host();
  for (int i = 0; i < n; ++i)
    ASSERT_EQ(sorted[i], keys[expect[i]]);
  std::size_t small = bytes - 1;
  EXPECT_EQ(cub::DeviceRadixSort::SortPairs(temp.data(), small, k_in.data(), k_out.data(),
                                            v_in.data(), v_out.data(), n),
            cudaErrorInvalidValue);
  std::size_t bigger = 0;  // enough temp storage for n + 1, but the arrays hold n
  cub::DeviceRadixSort::SortPairs(nullptr, bigger, k_in.data(), k_out.data(), v_in.data(),
                                  v_out.data(), n + 1);
  DeviceBuffer<unsigned char> temp_bigger(bigger);
  EXPECT_EQ(cub::DeviceRadixSort::SortPairs(temp_bigger.data(), bigger, k_in.data(), k_out.data(),
                                            v_in.data(), v_out.data(), n + 1),
            cudaErrorInvalidValue);
  EXPECT_NE(std::string(cudaGetErrorString(cudaGetLastError())).find("array 0 runs 8 bytes past"),
            std::string::npos);

  DeviceBuffer<std::uint32_t> sums(n);
  bytes = 0;
  ASSERT_EQ(cub::DeviceScan::InclusiveSum(nullptr, bytes, v_in.data(), sums.data(), n),
            cudaSuccess);
  DeviceBuffer<unsigned char> temp2(bytes);
  ASSERT_EQ(cub::DeviceScan::InclusiveSum(temp2.data(), bytes, v_in.data(), sums.data(), n),
            cudaSuccess);
  std::vector<std::uint32_t> inc(n);
  std::inclusive_scan(vals.begin(), vals.end(), inc.begin());
  EXPECT_EQ(sums.to_host(), inc);
  ASSERT_EQ(cub::DeviceScan::ExclusiveSum(temp2.data(), bytes, v_in.data(), v_in.data(), n),
            cudaSuccess);
  std::vector<std::uint32_t> exc(n);
  std::exclusive_scan(vals.begin(), vals.end(), exc.begin(), 0u);
  EXPECT_EQ(v_in.to_host(), exc);  // in place
}

__global__ void atomic_kernel(float* f, unsigned long long* c, int* m) {
  atomicAdd(f, 0.5f);
  atomicAdd(c, 1ull);
  atomicMax(m, int(blockIdx.x * blockDim.x + threadIdx.x));
}

TEST(CudaEmulation, AtomicsAccumulateOverTheGrid) {
  DeviceBuffer<float> f(1);
  DeviceBuffer<unsigned long long> c(1);
  DeviceBuffer<int> m(1);
  f.zero();
  c.zero();
  m.zero();
  RMGS_LAUNCH(atomic_kernel, 7, 96)(f.data(), c.data(), m.data());
  ASSERT_EQ(last_error().first, cudaSuccess);
  EXPECT_EQ(f.to_host()[0], 0.5f * 7 * 96);
  EXPECT_EQ(c.to_host()[0], 7ull * 96);
  EXPECT_EQ(m.to_host()[0], 7 * 96 - 1);
}

TEST(CudaEmulation, DeviceCheckNamesATooOldComputeCapability) {
  ASSERT_GT(rmgs::cuda::min_compute_capability(), 0);
  EXPECT_EQ(rmgs::cuda::unusable_reason(), "");  // the emulated device is 9.0
  setenv("RMGS_CUDA_EMULATION_CC", "7.0", 1);
  const std::string why = rmgs::cuda::unusable_reason();
  unsetenv("RMGS_CUDA_EMULATION_CC");
  EXPECT_NE(why.find("compute capability 7.0; this build has GPU code for"), std::string::npos)
      << why;
  EXPECT_EQ(rmgs::cuda::unusable_reason(), "");
}

}  // namespace
