// Device helpers shared by the kernels: launch sizes, the tile rectangle rule, quaternion
// rotation and the real SH basis, each written to match render/cpu/ operation by operation
// where the order affects float rounding.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>

#include "cuda/rasterizer.hpp"

// kernel<<<grid, block>>>(args): every launch is spelled RMGS_LAUNCH(kernel, grid, block)(args)
// so that the CPU emulation (cuda/emulation/device.hpp, defined there first) runs the same
// kernels in the GPU-less test build.
#ifndef RMGS_LAUNCH
#define RMGS_LAUNCH(kernel, grid, block) kernel<<<(grid), (block)>>>
#endif

namespace rmgs::cuda::detail {

constexpr int kThreads = 256;  // 1D kernels
inline unsigned blocks_for(std::size_t n) {
  return static_cast<unsigned>((n + kThreads - 1) / kThreads);
}

// Tiles [x0, x1) x [y0, y1) holding a pixel centre within mean ± radius
// (render::cpu::tile_rect, including its clamps against int overflow).
struct TileRect {
  int x0, y0, x1, y1;
  __device__ bool empty() const { return x1 <= x0 || y1 <= y0; }
  __device__ int count() const { return empty() ? 0 : (x1 - x0) * (y1 - y0); }
};
__device__ inline int tile_of(float p) {
  const float t = floorf(p / float(kTileSize));
  return t < -1.f ? -1 : (t > float(1 << 20) ? (1 << 20) : static_cast<int>(t));
}
__device__ inline int clamp_tile(int a, int hi) {
  return a < 0 ? 0 : (a > hi ? hi : a);
}
__device__ inline TileRect tile_rect(float u, float v, int radius, int tiles_x, int tiles_y) {
  TileRect r;
  r.x0 = clamp_tile(tile_of(u - float(radius)), tiles_x);
  r.x1 = clamp_tile(tile_of(u + float(radius)) + 1, tiles_x);
  r.y0 = clamp_tile(tile_of(v - float(radius)), tiles_y);
  r.y1 = clamp_tile(tile_of(v + float(radius)) + 1, tiles_y);
  return r;
}

// Row-major 3x3 helpers.
__device__ inline void quat_to_rot(float w, float x, float y, float z, float R[9]) {
  R[0] = 1.f - 2.f * (y * y + z * z);
  R[1] = 2.f * (x * y - w * z);
  R[2] = 2.f * (x * z + w * y);
  R[3] = 2.f * (x * y + w * z);
  R[4] = 1.f - 2.f * (x * x + z * z);
  R[5] = 2.f * (y * z - w * x);
  R[6] = 2.f * (x * z - w * y);
  R[7] = 2.f * (y * z + w * x);
  R[8] = 1.f - 2.f * (x * x + y * y);
}
// C = A B
__device__ inline void mul33(const float A[9], const float B[9], float C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}
// C = A Bᵀ
__device__ inline void mul33t(const float A[9], const float B[9], float C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      C[3 * i + j] =
          A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
}
// C = Aᵀ B
__device__ inline void mult33(const float A[9], const float B[9], float C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      C[3 * i + j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j];
}

// Real SH basis up to degree 3 (render::cpu::sh_basis, INRIA constants and signs). With
// `grad`, also dY_k/dd (3 per k) as if d were unconstrained.
__device__ inline void sh_basis(int degree, float x, float y, float z, float* Y,
                                float* grad = nullptr) {
  constexpr float C0 = 0.28209479177387814f, C1 = 0.4886025119029199f;
  constexpr float C2[5] = {1.0925484305920792f, -1.0925484305920792f, 0.31539156525252005f,
                           -1.0925484305920792f, 0.5462742152960396f};
  constexpr float C3[7] = {-0.5900435899266435f, 2.890611442640554f,   -0.4570457994644658f,
                           0.3731763325901154f,  -0.4570457994644658f, 1.445305721320277f,
                           -0.5900435899266435f};
  const auto set = [&](int k, float c, float v, float gx, float gy, float gz) {
    Y[k] = c * v;
    if (grad) {
      grad[3 * k] = c * gx;
      grad[3 * k + 1] = c * gy;
      grad[3 * k + 2] = c * gz;
    }
  };
  set(0, C0, 1.f, 0.f, 0.f, 0.f);
  if (degree < 1) return;
  set(1, -C1, y, 0.f, 1.f, 0.f);
  set(2, C1, z, 0.f, 0.f, 1.f);
  set(3, -C1, x, 1.f, 0.f, 0.f);
  if (degree < 2) return;
  const float xx = x * x, yy = y * y, zz = z * z;
  set(4, C2[0], x * y, y, x, 0.f);
  set(5, C2[1], y * z, 0.f, z, y);
  set(6, C2[2], 2.f * zz - xx - yy, -2.f * x, -2.f * y, 4.f * z);
  set(7, C2[3], x * z, z, 0.f, x);
  set(8, C2[4], xx - yy, 2.f * x, -2.f * y, 0.f);
  if (degree < 3) return;
  set(9, C3[0], y * (3.f * xx - yy), 6.f * x * y, 3.f * (xx - yy), 0.f);
  set(10, C3[1], x * y * z, y * z, x * z, x * y);
  set(11, C3[2], y * (4.f * zz - xx - yy), -2.f * x * y, 4.f * zz - xx - 3.f * yy, 8.f * y * z);
  set(12, C3[3], z * (2.f * zz - 3.f * xx - 3.f * yy), -6.f * x * z, -6.f * y * z,
      6.f * zz - 3.f * xx - 3.f * yy);
  set(13, C3[4], x * (4.f * zz - xx - yy), 4.f * zz - 3.f * xx - yy, -2.f * x * y, 8.f * x * z);
  set(14, C3[5], z * (xx - yy), 2.f * x * z, -2.f * y * z, xx - yy);
  set(15, C3[6], x * (xx - 3.f * yy), 3.f * (xx - yy), -6.f * x * y, 0.f);
}

// What the forward and backward compositing kernels both read: the projected splats, the
// per-tile depth-sorted lists and the view.
struct TileListArgs {
  const float *means2d, *conics, *opacities, *colors, *depths;
  const std::uint32_t *ranges, *ids;
  float bg[3];
  int width, height, tiles_x;
};

inline TileListArgs tile_list_args(const ProjectedDevice& proj, const TileBinsDevice& bins,
                                   const ViewParams& view, const float background[3]) {
  return {proj.means2d.data(),
          proj.conics.data(),
          proj.opacities.data(),
          proj.colors.data(),
          proj.depths.data(),
          bins.ranges.data(),
          bins.ids_sorted.data(),
          {background[0], background[1], background[2]},
          view.width,
          view.height,
          view.tiles_x};
}

}  // namespace rmgs::cuda::detail
