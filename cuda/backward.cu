// Backward compositing: the forward's tiles and pixels, walked back to front from each
// pixel's last used entry (n_taken), recovering the transmittance in front of each
// Gaussian as T / (1 - alpha) (the 3DGS scheme). The per-pixel terms are exactly the CPU's
// (render/cpu/backward.cpp). Each warp sums its 32 pixels' terms for the current Gaussian
// with __shfl_down_sync before one lane adds them to the Gaussian's screen-space gradient
// with atomicAdd: 32x fewer atomics than per-pixel adds, which otherwise serialize on the
// Gaussians that cover many pixels.
#include <cub/cub.cuh>

#include <climits>
#include <stdexcept>

#include "cuda/device_math.cuh"
#include "cuda/rasterizer.hpp"

namespace rmgs::cuda {
namespace {

constexpr float kMaxAlpha = 0.99f;
constexpr float kMinAlpha = 1.f / 255.f;

struct BackwardArgs {
  detail::TileListArgs list;
  const float* final_T;
  const std::uint32_t* n_taken;
  const float *dl_rgb, *dl_depth, *dl_alpha;  // nullable
  float* sg;                                  // n * kNumScreenGrads, accumulated
  float* slots;  // fixed-order mode: entries x kWarps x kNumScreenGrads, else null
};

constexpr int kWarps = kTileThreads / 32;

__device__ inline float warp_sum(float v) {
  for (int off = 16; off > 0; off >>= 1)
    v += __shfl_down_sync(0xffffffffu, v, off);
  return v;
}

__global__ void __launch_bounds__(kTileThreads) backward_kernel(const BackwardArgs a) {
  __shared__ std::uint32_t s_id[kTileThreads];
  __shared__ float2 s_xy[kTileThreads];
  __shared__ float4 s_co[kTileThreads];
  __shared__ float4 s_cz[kTileThreads];
  __shared__ int s_max_taken;

  const int tile = blockIdx.x;
  const int tx = tile % a.list.tiles_x, ty = tile / a.list.tiles_x;
  const int px = tx * kTileSize + int(threadIdx.x % kTileSize);
  const int py = ty * kTileSize + int(threadIdx.x / kTileSize);
  const bool inside = px < a.list.width && py < a.list.height;
  const unsigned lane = threadIdx.x & 31u;
  const std::uint32_t begin = a.list.ranges[2 * tile];

  // Pixel state: transmittance behind the current Gaussian, the composite behind it
  // normalized by that transmittance (3DGS accum_rec), the incoming gradients.
  float T = 1.f, ar = 0.f, ag = 0.f, ab = 0.f, ad = 0.f;
  float gr = 0.f, gg = 0.f, gb = 0.f, gd = 0.f, tgT = 0.f;
  int taken = 0;
  if (inside) {
    const std::size_t p = std::size_t(py) * a.list.width + px;
    T = a.final_T[p];
    taken = int(a.n_taken[p]);
    if (a.dl_rgb) {
      gr = a.dl_rgb[3 * p];
      gg = a.dl_rgb[3 * p + 1];
      gb = a.dl_rgb[3 * p + 2];
    }
    if (a.dl_depth) gd = a.dl_depth[p];
    // dL/dT_final through the background term and the alpha image (1 - T_final), times T.
    tgT = T * (gr * a.list.bg[0] + gg * a.list.bg[1] + gb * a.list.bg[2] -
               (a.dl_alpha ? a.dl_alpha[p] : 0.f));
  }
  if (threadIdx.x == 0) s_max_taken = 0;
  __syncthreads();
  if (taken > 0) atomicMax(&s_max_taken, taken);
  __syncthreads();
  // Entries at or behind every pixel's last used one contribute nothing.
  const int count = s_max_taken;

  for (int start = 0; start < count; start += kTileThreads) {
    __syncthreads();  // the previous batch is no longer read
    const int k = start + int(threadIdx.x);
    if (k < count) {
      const std::uint32_t id = a.list.ids[begin + std::uint32_t(count - 1 - k)];
      s_id[threadIdx.x] = id;
      s_xy[threadIdx.x] = make_float2(a.list.means2d[2 * id], a.list.means2d[2 * id + 1]);
      float o = a.list.opacities[id];
      if (!(logf(255.f * o) > 0.f)) o = 0.f;  // as the forward
      s_co[threadIdx.x] = make_float4(a.list.conics[3 * id], a.list.conics[3 * id + 1],
                                      a.list.conics[3 * id + 2], o);
      s_cz[threadIdx.x] = make_float4(a.list.colors[3 * id], a.list.colors[3 * id + 1],
                                      a.list.colors[3 * id + 2], a.list.depths[id]);
    }
    __syncthreads();
    const int batch = min(kTileThreads, count - start);
    for (int j = 0; j < batch; ++j) {
      const int entry = count - 1 - (start + j);  // index in the tile's list
      float v[kNumScreenGrads];
      for (int q = 0; q < kNumScreenGrads; ++q)
        v[q] = 0.f;
      bool contrib = false;
      if (entry < taken) {
        const float2 m = s_xy[j];
        const float4 co = s_co[j];
        const float dx = m.x - float(px), dy = m.y - float(py);
        const float power = -0.5f * (co.x * dx * dx + co.z * dy * dy) - co.y * dx * dy;
        const float G = expf(power);
        const float oG = co.w * G;
        const float alpha = fminf(kMaxAlpha, oG);
        if (power <= 0.f && alpha >= kMinAlpha) {
          contrib = true;
          const float4 cz = s_cz[j];
          const float one_minus = 1.f - alpha;
          const float tr_i = T / one_minus;  // transmittance in front of this Gaussian
          const float w = alpha * tr_i;
          v[kGR] = w * gr;
          v[kGG] = w * gg;
          v[kGB] = w * gb;
          v[kGZ] = w * gd;
          const float dalpha =
              tr_i * ((cz.x - ar) * gr + (cz.y - ag) * gg + (cz.z - ab) * gb + (cz.w - ad) * gd) -
              tgT / one_minus;
          ar = alpha * cz.x + one_minus * ar;
          ag = alpha * cz.y + one_minus * ag;
          ab = alpha * cz.z + one_minus * ab;
          ad = alpha * cz.w + one_minus * ad;
          T = tr_i;
          // Where alpha is clamped it is flat in o and G.
          const float da = oG < kMaxAlpha ? dalpha : 0.f;
          v[kGOpacity] = G * da;
          const float dpow = oG * da;
          v[kGMx] = -(dpow * (co.x * dx + co.y * dy));
          v[kGMy] = -(dpow * (co.z * dy + co.y * dx));
          v[kGCa] = -(0.5f * dpow * dx * dx);
          v[kGCb] = -(dpow * dx * dy);
          v[kGCc] = -(0.5f * dpow * dy * dy);
        }
      }
      if (!__any_sync(0xffffffffu, contrib)) continue;  // warp-uniform
      for (int q = 0; q < kNumScreenGrads; ++q)
        v[q] = warp_sum(v[q]);
      if (lane == 0) {
        if (a.slots) {  // fixed order: this warp's own slot of this entry
          float* dst =
              a.slots + ((std::size_t(begin) + std::size_t(entry)) * kWarps + threadIdx.x / 32) *
                            kNumScreenGrads;
          for (int q = 0; q < kNumScreenGrads; ++q)
            dst[q] = v[q];
        } else {
          float* dst = a.sg + std::size_t(s_id[j]) * kNumScreenGrads;
          for (int q = 0; q < kNumScreenGrads; ++q)
            if (v[q] != 0.f) atomicAdd(dst + q, v[q]);
        }
      }
    }
  }
}

__global__ void iota_kernel(std::size_t m, std::uint32_t* out) {
  const std::size_t k = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (k < m) out[k] = static_cast<std::uint32_t>(k);
}

// Per Gaussian: its entries in tile order (by_gaussian[offsets[i] - touched[i] ..
// offsets[i])), each entry's warp slots in warp order.
__global__ void fixed_order_sum_kernel(std::size_t n, const std::uint32_t* offsets,
                                       const std::uint32_t* touched,
                                       const std::uint32_t* by_gaussian, const float* slots,
                                       float* sg) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n || touched[i] == 0) return;
  float acc[kNumScreenGrads];
  for (int q = 0; q < kNumScreenGrads; ++q)
    acc[q] = 0.f;
  for (std::uint32_t e = offsets[i] - touched[i]; e < offsets[i]; ++e) {
    const float* src = slots + std::size_t(by_gaussian[e]) * kWarps * kNumScreenGrads;
    for (int w = 0; w < kWarps; ++w)
      for (int q = 0; q < kNumScreenGrads; ++q)
        acc[q] += src[w * kNumScreenGrads + q];
  }
  for (int q = 0; q < kNumScreenGrads; ++q)
    sg[i * kNumScreenGrads + q] += acc[q];
}

}  // namespace

void composite_backward(const ProjectedDevice& proj, std::size_t n, const TileBinsDevice& bins,
                        const ViewParams& view, const float background[3], const FrameDevice& frame,
                        const float* dl_rgb, const float* dl_depth, const float* dl_alpha,
                        float* screen_grads, FixedOrderScratch* fixed_order) {
  const int num_tiles = view.tiles_x * view.tiles_y;
  if (num_tiles == 0 || bins.entries == 0) return;
  BackwardArgs a{detail::tile_list_args(proj, bins, view, background),
                 frame.final_T.data(),
                 frame.n_taken.data(),
                 dl_rgb,
                 dl_depth,
                 dl_alpha,
                 screen_grads,
                 nullptr};
  const std::size_t m = bins.entries;
  if (fixed_order) {
    // Slots never written (warps without a contribution) must read as 0.
    fixed_order->slots.resize(m * kWarps * kNumScreenGrads);
    fixed_order->slots.zero();
    a.slots = fixed_order->slots.data();
  }
  RMGS_LAUNCH(backward_kernel, num_tiles, kTileThreads)(a);
  RMGS_CUDA_CHECK_LAUNCH();
  if (!fixed_order) return;

  // The entries of each Gaussian in tile order: a stable sort of the (tile, depth)-sorted
  // entries by Gaussian index. Gaussian i's entries then sit exactly where the prefix sum
  // of tiles touched puts them.
  FixedOrderScratch& f = *fixed_order;
  f.iota.resize(m);
  f.keys_out.resize(m);
  f.by_gaussian.resize(m);
  RMGS_LAUNCH(iota_kernel, detail::blocks_for(m), detail::kThreads)(m, f.iota.data());
  RMGS_CUDA_CHECK_LAUNCH();
  int id_bits = 1;
  while (id_bits < 32 && (std::size_t(1) << id_bits) < n)
    ++id_bits;
  std::size_t bytes = 0;
  RMGS_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(
      nullptr, bytes, bins.ids_sorted.data(), f.keys_out.data(), f.iota.data(),
      f.by_gaussian.data(), static_cast<int>(m), 0, id_bits));
  if (f.temp.size() < bytes) f.temp.resize(bytes);
  RMGS_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(
      f.temp.data(), bytes, bins.ids_sorted.data(), f.keys_out.data(), f.iota.data(),
      f.by_gaussian.data(), static_cast<int>(m), 0, id_bits));
  RMGS_LAUNCH(fixed_order_sum_kernel, detail::blocks_for(n), detail::kThreads)
  (n, bins.offsets.data(), proj.tiles_touched.data(), f.by_gaussian.data(), f.slots.data(),
   screen_grads);
  RMGS_CUDA_CHECK_LAUNCH();
}

}  // namespace rmgs::cuda
