// Forward compositing: one 16x16 thread block per tile, one thread per pixel, front to back
// over the tile's depth-sorted entries, which the block stages through shared memory in
// batches of 256. The per-pixel rules are the CPU's (render/cpu/forward.cpp, 3DGS):
//   power = -0.5 (a dx² + c dy²) - b dx dy, skipped when > 0;
//   alpha = min(0.99, o exp(power)), skipped below 1/255;
//   the pixel stops (without that Gaussian) once T (1 - alpha) would fall under 1e-4.
// Pixels beyond the image (sizes not multiples of 16) run the loop as finished ones, so
// every thread reaches every barrier.
#include <cuda_runtime.h>

#include "cuda/device_math.cuh"
#include "cuda/rasterizer.hpp"

namespace rmgs::cuda {
namespace {

constexpr float kMaxAlpha = 0.99f;
constexpr float kMinAlpha = 1.f / 255.f;
constexpr float kMinTransmittance = 1e-4f;

struct ForwardArgs {
  detail::TileListArgs list;
  float *rgb, *depth, *alpha, *final_T;
  std::uint32_t *contributors, *n_taken;
  std::uint8_t* visible;
};

__global__ void __launch_bounds__(kTileThreads) forward_kernel(const ForwardArgs a) {
  __shared__ std::uint32_t s_id[kTileThreads];
  __shared__ float2 s_xy[kTileThreads];
  __shared__ float4 s_co[kTileThreads];  // conic a, b, c, opacity
  __shared__ float4 s_cz[kTileThreads];  // colour r, g, b, depth

  const int tile = blockIdx.x;
  const int tx = tile % a.list.tiles_x, ty = tile / a.list.tiles_x;
  const int px = tx * kTileSize + int(threadIdx.x % kTileSize);
  const int py = ty * kTileSize + int(threadIdx.x / kTileSize);
  const bool inside = px < a.list.width && py < a.list.height;
  const unsigned lane = threadIdx.x & 31u;
  const std::uint32_t begin = a.list.ranges[2 * tile], end = a.list.ranges[2 * tile + 1];
  const int count = int(end - begin);

  bool done = !inside;
  float T = 1.f, r = 0.f, g = 0.f, b = 0.f, d = 0.f;
  std::uint32_t taken = 0, contributors = 0;
  for (int start = 0; start < count; start += kTileThreads) {
    // Every pixel of the tile finished: the rest of the list cannot change anything.
    if (__syncthreads_count(done) == kTileThreads) break;
    const int k = start + int(threadIdx.x);
    if (k < count) {
      const std::uint32_t id = a.list.ids[begin + k];
      s_id[threadIdx.x] = id;
      s_xy[threadIdx.x] = make_float2(a.list.means2d[2 * id], a.list.means2d[2 * id + 1]);
      float o = a.list.opacities[id];
      // As the CPU's clip box: a Gaussian with 255 o <= 1 never reaches alpha 1/255.
      if (!(logf(255.f * o) > 0.f)) o = 0.f;
      s_co[threadIdx.x] = make_float4(a.list.conics[3 * id], a.list.conics[3 * id + 1],
                                      a.list.conics[3 * id + 2], o);
      s_cz[threadIdx.x] = make_float4(a.list.colors[3 * id], a.list.colors[3 * id + 1],
                                      a.list.colors[3 * id + 2], a.list.depths[id]);
    }
    __syncthreads();
    const int batch = min(kTileThreads, count - start);
    for (int j = 0; j < batch; ++j) {  // same trip count in every thread: warp votes are safe
      bool took = false;
      if (!done) {
        const float2 m = s_xy[j];
        const float4 co = s_co[j];
        const float dx = m.x - float(px), dy = m.y - float(py);
        const float power = -0.5f * (co.x * dx * dx + co.z * dy * dy) - co.y * dx * dy;
        if (power <= 0.f) {
          const float alpha = fminf(kMaxAlpha, co.w * expf(power));
          if (alpha >= kMinAlpha) {
            const float next = T * (1.f - alpha);
            if (next < kMinTransmittance) {
              done = true;
            } else {
              const float4 cz = s_cz[j];
              const float w = alpha * T;
              r += cz.x * w;
              g += cz.y * w;
              b += cz.z * w;
              d += cz.w * w;
              T = next;
              taken = std::uint32_t(start + j + 1);
              ++contributors;
              took = true;
            }
          }
        }
      }
      // One store per warp instead of one per pixel (all stores write the same 1).
      if (__any_sync(0xffffffffu, took) && lane == 0) a.visible[s_id[j]] = 1;
    }
    __syncthreads();  // the next batch overwrites shared memory
  }
  if (!inside) return;
  const std::size_t p = std::size_t(py) * a.list.width + px;
  a.rgb[3 * p] = r + T * a.list.bg[0];
  a.rgb[3 * p + 1] = g + T * a.list.bg[1];
  a.rgb[3 * p + 2] = b + T * a.list.bg[2];
  a.depth[p] = d;
  a.alpha[p] = 1.f - T;
  a.final_T[p] = T;
  a.contributors[p] = contributors;
  a.n_taken[p] = taken;
}

}  // namespace

void composite_forward(const ProjectedDevice& proj, std::size_t n, const TileBinsDevice& bins,
                       const ViewParams& view, const float background[3], FrameDevice& frame) {
  const std::size_t npix = std::size_t(view.width) * view.height;
  frame.width = view.width;
  frame.height = view.height;
  frame.rgb.resize(3 * npix);
  frame.depth.resize(npix);
  frame.alpha.resize(npix);
  frame.final_T.resize(npix);
  frame.contributors.resize(npix);
  frame.n_taken.resize(npix);
  frame.visible.resize(n);
  frame.visible.zero();
  const int num_tiles = view.tiles_x * view.tiles_y;
  if (num_tiles == 0) return;
  ForwardArgs a{detail::tile_list_args(proj, bins, view, background),
                frame.rgb.data(),
                frame.depth.data(),
                frame.alpha.data(),
                frame.final_T.data(),
                frame.contributors.data(),
                frame.n_taken.data(),
                frame.visible.data()};
  RMGS_LAUNCH(forward_kernel, num_tiles, kTileThreads)(a);
  RMGS_CUDA_CHECK_LAUNCH();
}

}  // namespace rmgs::cuda
