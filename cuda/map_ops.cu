// Map operations on device memory (cuda/map_ops.hpp).
#include <cub/cub.cuh>

#include "cuda/device_math.cuh"
#include "cuda/map_ops.hpp"

namespace rmgs::cuda {
namespace {

using detail::blocks_for;
using detail::kThreads;

__global__ void flags_kernel(const std::uint8_t* keep, std::size_t n, std::uint32_t* flags) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n) flags[i] = keep[i] ? 1u : 0u;
}

template <class T>
__global__ void compact_kernel(const T* __restrict__ src, T* __restrict__ dst, std::size_t n,
                               int width, const std::uint8_t* keep, const std::uint32_t* index) {
  const std::size_t t = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t >= n * std::size_t(width)) return;
  const std::size_t i = t / width;
  if (keep[i]) dst[std::size_t(index[i]) * width + t % width] = src[t];
}

struct Rigid {
  float R[9], t[3], q[4];  // row-major rotation, translation, its quaternion (w, x, y, z)
};

__global__ void transform_kernel(std::size_t n, float* means, float* rotations,
                                 const std::uint32_t* seg, std::uint32_t segment, Rigid X) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n || seg[i] != segment) return;
  float* m = means + 3 * i;
  const float x = m[0], y = m[1], z = m[2];
  for (int r = 0; r < 3; ++r)
    m[r] = X.R[3 * r] * x + X.R[3 * r + 1] * y + X.R[3 * r + 2] * z + X.t[r];
  float* q = rotations + 4 * i;
  // Hamilton product q_T ⊗ q, as Eigen's Quaternion operator* on the CPU.
  const float w1 = X.q[0], x1 = X.q[1], y1 = X.q[2], z1 = X.q[3];
  const float w2 = q[0], x2 = q[1], y2 = q[2], z2 = q[3];
  q[0] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2;
  q[1] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2;
  q[2] = w1 * y2 + y1 * w2 + z1 * x2 - x1 * z2;
  q[3] = w1 * z2 + z1 * w2 + x1 * y2 - y1 * x2;
}

__global__ void frozen_kernel(std::uint8_t* frozen, const std::uint32_t* seg, std::size_t n,
                              std::uint32_t segment, std::uint8_t value) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n && seg[i] == segment) frozen[i] = value;
}

__global__ void or_kernel(std::uint8_t* acc, const std::uint8_t* add, std::size_t n) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n && add[i]) acc[i] = 1;
}

__global__ void update_kernel(const std::uint8_t* visible, const std::uint8_t* frozen,
                              std::size_t n, std::uint8_t* update, unsigned long long* count) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const bool vis = i < n && visible[i];
  if (i < n) update[i] = vis && !frozen[i] ? 1 : 0;
  const unsigned votes = __ballot_sync(0xffffffffu, vis);
  if ((threadIdx.x & 31u) == 0 && votes) atomicAdd(count, (unsigned long long)__popc(votes));
}

}  // namespace

std::size_t keep_indices(const std::uint8_t* keep, std::size_t n,
                         DeviceBuffer<std::uint32_t>& index, DeviceBuffer<unsigned char>& temp) {
  if (n == 0) return 0;
  DeviceBuffer<std::uint32_t> flags(n);
  index.resize(n);
  RMGS_LAUNCH(flags_kernel, blocks_for(n), kThreads)(keep, n, flags.data());
  RMGS_CUDA_CHECK_LAUNCH();
  std::size_t bytes = 0;
  RMGS_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, bytes, flags.data(), index.data(),
                                                static_cast<int>(n)));
  if (temp.size() < bytes) temp.resize(bytes);
  RMGS_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(temp.data(), bytes, flags.data(), index.data(),
                                                static_cast<int>(n)));
  std::uint32_t last_index = 0, last_flag = 0;
  index.download_range(&last_index, n - 1, 1);
  flags.download_range(&last_flag, n - 1, 1);
  return std::size_t(last_index) + last_flag;
}

template <class T>
void compact_rows(DeviceBuffer<T>& buf, std::size_t n, int width, const std::uint8_t* keep,
                  const std::uint32_t* index, std::size_t kept) {
  const std::size_t total = n * std::size_t(width);
  if (total == 0) {
    buf.resize(0);
    return;
  }
  DeviceBuffer<T> dst(kept * std::size_t(width));
  RMGS_LAUNCH(compact_kernel<T>, blocks_for(total), kThreads)
  (buf.data(), dst.data(), n, width, keep, index);
  RMGS_CUDA_CHECK_LAUNCH();
  buf = std::move(dst);
}

template void compact_rows<float>(DeviceBuffer<float>&, std::size_t, int, const std::uint8_t*,
                                  const std::uint32_t*, std::size_t);
template void compact_rows<std::uint32_t>(DeviceBuffer<std::uint32_t>&, std::size_t, int,
                                          const std::uint8_t*, const std::uint32_t*, std::size_t);
template void compact_rows<std::uint8_t>(DeviceBuffer<std::uint8_t>&, std::size_t, int,
                                         const std::uint8_t*, const std::uint32_t*, std::size_t);

void transform_segment(DeviceGaussians& g, const std::uint32_t* segment_ids, std::uint32_t segment,
                       const float R[9], const float t[3], const float qT[4]) {
  if (g.n == 0) return;
  Rigid X{};
  for (int k = 0; k < 9; ++k)
    X.R[k] = R[k];
  for (int k = 0; k < 3; ++k)
    X.t[k] = t[k];
  for (int k = 0; k < 4; ++k)
    X.q[k] = qT[k];
  RMGS_LAUNCH(transform_kernel, blocks_for(g.n), kThreads)
  (g.n, g.means.data(), g.rotations.data(), segment_ids, segment, X);
  RMGS_CUDA_CHECK_LAUNCH();
}

void set_frozen(std::uint8_t* frozen, const std::uint32_t* segment_ids, std::size_t n,
                std::uint32_t segment, std::uint8_t value) {
  if (n == 0) return;
  RMGS_LAUNCH(frozen_kernel, blocks_for(n), kThreads)(frozen, segment_ids, n, segment, value);
  RMGS_CUDA_CHECK_LAUNCH();
}

void or_into(std::uint8_t* acc, const std::uint8_t* add, std::size_t n) {
  if (n == 0) return;
  RMGS_LAUNCH(or_kernel, blocks_for(n), kThreads)(acc, add, n);
  RMGS_CUDA_CHECK_LAUNCH();
}

std::size_t update_mask(const std::uint8_t* visible, const std::uint8_t* frozen, std::size_t n,
                        std::uint8_t* update, DeviceBuffer<unsigned long long>& counter) {
  if (n == 0) return 0;
  counter.resize(1);
  counter.zero();
  RMGS_LAUNCH(update_kernel, blocks_for(n), kThreads)(visible, frozen, n, update, counter.data());
  RMGS_CUDA_CHECK_LAUNCH();
  unsigned long long c = 0;
  counter.download(&c, 1);
  return std::size_t(c);
}

}  // namespace rmgs::cuda
