// The GPU rasterizer's stages, with the CPU reference's math (render/cpu/rasterizer.hpp):
//   project()            per Gaussian: EWA projection, culling, SH colour, tiles touched
//   bin_tiles()          (tile, depth) 64-bit keys, CUB radix sort, per-tile ranges
//   composite_forward()  per 16x16 tile, one thread per pixel, front to back
//   composite_backward() back to front, warp-reduced screen-space gradients
//   project_backward()   screen-space gradients to the parameters
// Plain C++ interface (device pointers and DeviceBuffers) so host code can drive it; the
// kernels live in the .cu files. Everything runs on the default stream, in order.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cuda/device_buffer.hpp"

namespace rmgs::render {
struct Camera;  // render/camera.hpp (Eigen) stays out of the .cu files
}

namespace rmgs::cuda {

constexpr int kTileSize = 16;  // pixels, as in 3DGS and the CPU backend
constexpr int kTileThreads = kTileSize * kTileSize;

// Screen-space gradient per Gaussian, in this order (the CPU backward's order):
// mean (u, v), conic (a, b, c), opacity, colour (r, g, b), depth.
enum ScreenGrad : int {
  kGMx,
  kGMy,
  kGCa,
  kGCb,
  kGCc,
  kGOpacity,
  kGR,
  kGG,
  kGB,
  kGZ,
  kNumScreenGrads
};

// The camera in float, with what both passes derive from it (render::cpu::ViewT).
struct ViewParams {
  float R[9];  // row-major rotation of T_camera_world
  float t[3];
  float centre[3];  // camera centre, world frame
  float fx, fy, cx, cy, near_m, far_m;
  float lim_x, lim_y;  // 1.3 tan(fov / 2): clamp of x/z, y/z in the EWA Jacobian
  int width, height, tiles_x, tiles_y;
};
// Throws std::invalid_argument on an invalid camera (Camera::check).
ViewParams make_view(const render::Camera& cam);

// A map's parameters in device memory, the layout of map::Gaussians (pre-activation):
// means 3n, log_scales 3n, rotations 4n (w, x, y, z), opacity n, sh n * coeffs * 3.
struct DeviceGaussians {
  int sh_degree = 0;
  std::size_t n = 0;
  DeviceBuffer<float> means, log_scales, rotations, opacity, sh;

  int sh_coeffs() const { return (sh_degree + 1) * (sh_degree + 1); }
  // Sizes every array for `count` Gaussians (contents undefined / kept with `keep`).
  void resize(std::size_t count, bool keep);
  void zero();
};

// Per-Gaussian screen-space data (render::cpu::ProjectedT).
struct ProjectedDevice {
  DeviceBuffer<float> means2d;                // 2n: u, v
  DeviceBuffer<float> conics;                 // 3n: a, b, c of the inverse 2D covariance
  DeviceBuffer<float> depths;                 // n: camera z
  DeviceBuffer<float> colors;                 // 3n: max(SH + 0.5, 0)
  DeviceBuffer<float> opacities;              // n: sigmoid(logit)
  DeviceBuffer<std::uint8_t> clamped;         // n: bit c where channel c was clamped
  DeviceBuffer<std::int32_t> radii;           // n: 0 = culled
  DeviceBuffer<std::uint32_t> tiles_touched;  // n: tiles of the screen box
};

// Tile lists: entries sorted by (tile, depth), and each tile's entry range.
struct TileBinsDevice {
  std::size_t entries = 0;
  DeviceBuffer<std::uint32_t> offsets;  // n: inclusive prefix sum of tiles_touched
  DeviceBuffer<std::uint64_t> keys, keys_sorted;
  DeviceBuffer<std::uint32_t> ids, ids_sorted;  // Gaussian index per entry
  DeviceBuffer<std::uint32_t> ranges;           // 2 per tile: [begin, end) into the entries
  DeviceBuffer<unsigned char> temp;             // CUB scratch
};

// Per-pixel outputs and what the backward pass needs from the forward.
struct FrameDevice {
  int width = 0, height = 0;
  DeviceBuffer<float> rgb, depth, alpha, final_T;
  DeviceBuffer<std::uint32_t> contributors;
  DeviceBuffer<std::uint32_t> n_taken;  // per pixel: tile-list entries up to the last used
  DeviceBuffer<std::uint8_t> visible;   // per Gaussian
};

void project(const DeviceGaussians& g, const ViewParams& view, ProjectedDevice& out);
void bin_tiles(const ProjectedDevice& proj, std::size_t n, const ViewParams& view,
               TileBinsDevice& bins);
void composite_forward(const ProjectedDevice& proj, std::size_t n, const TileBinsDevice& bins,
                       const ViewParams& view, const float background[3], FrameDevice& frame);
// dl_* are device images (null: the loss does not depend on that image). screen_grads
// (n * kNumScreenGrads) must be zeroed by the caller: the kernel accumulates with atomics.
//
// With `fixed_order` (BackendConfig::deterministic) the float atomics are replaced by a
// fixed-order reduction, so the result is bit-identical from run to run: each warp writes
// its sum per (entry, warp) slot, then one thread per Gaussian adds its slots in tile order
// (a second, stable sort of the entries by Gaussian). Slower, and ~320 bytes per entry of
// scratch: for tests. The scratch lives in `fixed_order`.
struct FixedOrderScratch {
  DeviceBuffer<float> slots;  // entries x warps x kNumScreenGrads
  DeviceBuffer<std::uint32_t> iota, keys_out, by_gaussian;
  DeviceBuffer<unsigned char> temp;
};
void composite_backward(const ProjectedDevice& proj, std::size_t n, const TileBinsDevice& bins,
                        const ViewParams& view, const float background[3], const FrameDevice& frame,
                        const float* dl_rgb, const float* dl_depth, const float* dl_alpha,
                        float* screen_grads, FixedOrderScratch* fixed_order = nullptr);
// ACCUMULATES the parameter gradients into `grads` (same size and degree as g); culled
// Gaussians receive nothing. means2d (2n, nullable) receives the screen mean gradient (+=).
void project_backward(const DeviceGaussians& g, const ViewParams& view, const ProjectedDevice& proj,
                      const float* screen_grads, DeviceGaussians& grads, float* means2d);

}  // namespace rmgs::cuda
