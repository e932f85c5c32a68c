// The CPU reference differentiable Gaussian rasterizer (the INRIA 3DGS / gsplat math):
// EWA projection, 16x16 tile binning with per-tile front-to-back depth order,
// alpha compositing of RGB, expected depth and accumulated alpha, and the exact backward
// pass of all three images to every Gaussian parameter and to the projected 2D means.
//
// Frames and units: Gaussians live in the world frame (metres); the Camera maps world to
// camera with T_camera_world (OpenCV frame); screen quantities are in pixels with pixel
// centres at integer coordinates. Images follow render/images.hpp (row-major, RGB
// interleaved). Everything is templated on the scalar: float for production, double for
// gradient checks; the float path never computes in double.
//
// Threads: both passes run tbb::parallel_for over tiles. Every reduction has a fixed order
// (per-tile accumulation into per-(tile, Gaussian) slots, then a per-Gaussian sum in tile
// order), so results are bit-identical across runs and thread counts in either mode.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "render/camera.hpp"
#include "render/cpu/projection.hpp"
#include "render/cpu/splat.hpp"
#include "render/cpu/tile_binning.hpp"
#include "render/images.hpp"

namespace rmgs::render::cpu {

struct RasterOptions {
  std::array<double, 3> background{0, 0, 0};  // RGB added with weight T_final
  // Kept for parity with the CUDA backend, where it selects a slower fixed-order
  // reduction. The CPU rasterizer is always deterministic, so it changes nothing here.
  bool deterministic = false;
};

// What the forward pass leaves for the backward pass. Owned by the caller; valid for the
// Gaussians and camera it was made with.
template <class T>
struct ForwardState {
  int width = 0, height = 0;
  ProjectedT<T> proj;                    // per-Gaussian screen-space data
  TileBins bins;                         // per-tile depth-sorted lists
  std::vector<detail::Splat<T>> splats;  // per Gaussian: the compositing record
  std::vector<T> final_T;                // per pixel: transmittance after the last Gaussian
  std::vector<std::uint32_t> n_taken;    // per pixel: list entries up to the last one used
  // Working memory, kept so that the next render with this state reuses it.
  BinScratch bin_scratch;
  // Some pixel took the entry: per list slot (TileBins::slots, Gaussian-major, so each
  // Gaussian's visible flag reads its own contiguous run, with no write race), and per list
  // entry in tile order (what the backward walks).
  std::vector<std::uint8_t> used;
  std::vector<std::uint8_t> entry_hit;
};

// Buffers of the backward pass, kept by a caller that renders repeatedly so that each pass
// reuses the last one's memory instead of faulting in fresh pages (tens of MB per pass).
template <class T>
struct BackwardScratch {
  ScreenGradsT<T> screen;     // per Gaussian
  std::vector<T> slot_grads;  // per list entry, the screen-space gradient terms
};

// Renders `g` into `cam`. When `state` is non-null it is filled for backward().
// Throws std::invalid_argument on an invalid camera or inconsistent Gaussians.
template <class T>
RenderImagesT<T> forward(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
                         ForwardState<T>* state = nullptr);
// The same into `out` (overwritten; its storage is reused), for callers that render
// repeatedly.
template <class T>
void forward_into(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
                  ForwardState<T>* state, RenderImagesT<T>& out);

// The compositing stage alone, from already projected Gaussians (bins and composites).
// forward() = project() + this; exposed so tests can perturb screen-space quantities
// (e.g. means2d) and so other backends can be checked stage by stage.
template <class T>
RenderImagesT<T> rasterize_projected(const ProjectedT<T>& proj, const Camera& cam,
                                     const RasterOptions& opt, ForwardState<T>* state = nullptr);
template <class T>
void rasterize_projected_into(const ProjectedT<T>& proj, const Camera& cam,
                              const RasterOptions& opt, ForwardState<T>* state,
                              RenderImagesT<T>& out);

// Gradients of a loss with respect to the images (empty vectors: zero) back to the
// Gaussian parameters (pre-activation) and to the projected 2D means (pixels).
// `out` is overwritten (resized to g.size(), same SH degree; storage of that shape is
// reused). Culled Gaussians get zeros. `scratch` (optional) is reused across calls.
template <class T>
void backward(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
              const ForwardState<T>& state, const ImageGradsT<T>& dL_dimages,
              GaussianGradsT<T>& out, BackwardScratch<T>* scratch = nullptr);

// The compositing stage's backward alone: image gradients to screen-space gradients.
// `slot_grads` (optional) is the per-entry buffer to reuse.
template <class T>
void rasterize_backward(const Camera& cam, const RasterOptions& opt, const ForwardState<T>& state,
                        const ImageGradsT<T>& dL_dimages, ScreenGradsT<T>& out,
                        std::vector<T>* slot_grads = nullptr);

}  // namespace rmgs::render::cpu
