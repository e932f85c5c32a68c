// Tile binning: every (tile, Gaussian) overlap becomes one entry with a 64-bit key
// (tile << 32 | depth as an order-preserving uint32), sorted by one CUB radix sort, then
// each tile's range of the sorted entries is found by comparing neighbouring keys.
//
// Why the order equals the CPU's (per tile: depth ascending, ties by Gaussian index): the
// entries are written in Gaussian order (the prefix sum of tiles touched gives each
// Gaussian its slice), and CUB's radix sort is stable, so equal keys keep that order.
#include <cub/cub.cuh>

#include <climits>
#include <stdexcept>
#include <string>

#include "cuda/device_math.cuh"
#include "cuda/rasterizer.hpp"

namespace rmgs::cuda {
namespace {

using detail::kThreads;

// Float bits that sort like the float values (negative ones too, were a camera to have
// near <= 0): flip all bits of negatives, only the sign bit of positives.
__device__ inline std::uint32_t depth_bits(float z) {
  const std::uint32_t u = __float_as_uint(z);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

__global__ void emit_keys_kernel(std::size_t n, const float* __restrict__ means2d,
                                 const std::int32_t* __restrict__ radii,
                                 const float* __restrict__ depths,
                                 const std::uint32_t* __restrict__ offsets,
                                 const std::uint32_t* __restrict__ touched, int tiles_x,
                                 int tiles_y, std::uint64_t* __restrict__ keys,
                                 std::uint32_t* __restrict__ ids) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n || radii[i] <= 0 || touched[i] == 0) return;
  const detail::TileRect r =
      detail::tile_rect(means2d[2 * i], means2d[2 * i + 1], radii[i], tiles_x, tiles_y);
  std::uint32_t e = offsets[i] - touched[i];  // inclusive scan: this Gaussian's first entry
  const std::uint64_t z = depth_bits(depths[i]);
  for (int ty = r.y0; ty < r.y1; ++ty)
    for (int tx = r.x0; tx < r.x1; ++tx) {
      keys[e] = (std::uint64_t(ty * tiles_x + tx) << 32) | z;
      ids[e] = static_cast<std::uint32_t>(i);
      ++e;
    }
}

__global__ void tile_ranges_kernel(std::size_t m, const std::uint64_t* __restrict__ keys,
                                   std::uint32_t* __restrict__ ranges) {
  const std::size_t k = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (k >= m) return;
  const std::uint32_t tile = static_cast<std::uint32_t>(keys[k] >> 32);
  if (k == 0 || static_cast<std::uint32_t>(keys[k - 1] >> 32) != tile)
    ranges[2 * tile] = static_cast<std::uint32_t>(k);
  if (k + 1 == m || static_cast<std::uint32_t>(keys[k + 1] >> 32) != tile)
    ranges[2 * tile + 1] = static_cast<std::uint32_t>(k + 1);
}

// Grows the CUB scratch to `bytes`.
void* scratch(TileBinsDevice& bins, std::size_t bytes) {
  if (bins.temp.size() < bytes) bins.temp.resize(bytes);
  return bins.temp.data();
}

}  // namespace

void bin_tiles(const ProjectedDevice& proj, std::size_t n, const ViewParams& view,
               TileBinsDevice& bins) {
  const int num_tiles = view.tiles_x * view.tiles_y;
  bins.ranges.resize(2 * std::size_t(num_tiles));
  bins.ranges.zero();  // tiles without entries keep [0, 0)
  bins.entries = 0;
  if (n == 0) return;
  if (n > std::size_t(INT_MAX))
    throw std::runtime_error("cuda::bin_tiles: more than INT_MAX Gaussians");
  bins.offsets.resize(n);
  std::size_t bytes = 0;
  RMGS_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, bytes, proj.tiles_touched.data(),
                                                bins.offsets.data(), static_cast<int>(n)));
  void* tmp = scratch(bins, bytes);
  RMGS_CUDA_CHECK(cub::DeviceScan::InclusiveSum(tmp, bytes, proj.tiles_touched.data(),
                                                bins.offsets.data(), static_cast<int>(n)));
  std::uint32_t m = 0;  // the one host sync of the forward pass: the entry count
  bins.offsets.download_range(&m, n - 1, 1);
  bins.entries = m;
  if (m == 0) return;
  if (m > std::uint32_t(INT_MAX))
    throw std::runtime_error("cuda::bin_tiles: " + std::to_string(m) +
                             " tile entries exceed the sort's int range");
  bins.keys.resize(m);
  bins.keys_sorted.resize(m);
  bins.ids.resize(m);
  bins.ids_sorted.resize(m);
  RMGS_LAUNCH(emit_keys_kernel, detail::blocks_for(n), kThreads)
  (n, proj.means2d.data(), proj.radii.data(), proj.depths.data(), bins.offsets.data(),
   proj.tiles_touched.data(), view.tiles_x, view.tiles_y, bins.keys.data(), bins.ids.data());
  RMGS_CUDA_CHECK_LAUNCH();
  // Only the bits in use: 32 of depth, and as many tile bits as the tile count needs.
  int tile_bits = 0;
  while ((1ll << tile_bits) < num_tiles)
    ++tile_bits;
  const int end_bit = 32 + tile_bits;
  bytes = 0;
  RMGS_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(
      nullptr, bytes, bins.keys.data(), bins.keys_sorted.data(), bins.ids.data(),
      bins.ids_sorted.data(), static_cast<int>(m), 0, end_bit));
  tmp = scratch(bins, bytes);
  RMGS_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(
      tmp, bytes, bins.keys.data(), bins.keys_sorted.data(), bins.ids.data(),
      bins.ids_sorted.data(), static_cast<int>(m), 0, end_bit));
  RMGS_LAUNCH(tile_ranges_kernel, detail::blocks_for(m), kThreads)
  (m, bins.keys_sorted.data(), bins.ranges.data());
  RMGS_CUDA_CHECK_LAUNCH();
}

}  // namespace rmgs::cuda
