// Internal to the CPU rasterizer: the per-tile Gaussian record shared by the forward and
// backward compositing loops, and the alpha rules both must apply identically.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "render/cpu/projection.hpp"
#include "render/cpu/tile_binning.hpp"

namespace rmgs::render::cpu::detail {

// One list entry, gathered contiguously per tile so the pixel loop streams through memory.
template <class T>
struct Splat {
  T mx, my;      // screen mean, pixels
  T ca, cb, cc;  // conic
  T opacity;
  T r, g, b;
  T z;
  T ex, ey;     // half extents (pixels) of the region where alpha >= 1/255; < 0: nowhere
  T min_power;  // below it alpha < 1/255 for sure: skips exp() (conservative bound)
};

template <class T>
void gather_tile(const ProjectedT<T>& proj, const TileBins& bins, int tile,
                 std::vector<Splat<T>>& out) {
  const std::uint32_t b = bins.tile_offsets[tile], e = bins.tile_offsets[tile + 1];
  out.resize(e - b);
  constexpr std::uint32_t kAhead = 8;  // entries: their Gaussians are scattered in memory
  for (std::uint32_t k = b; k < e; ++k) {
    if (k + kAhead < e) {
      const std::uint32_t f = bins.ids[k + kAhead];
      __builtin_prefetch(&proj.means2d[f]);
      __builtin_prefetch(&proj.conics[f]);
      __builtin_prefetch(&proj.colors[f]);
      __builtin_prefetch(&proj.opacities[f]);
      __builtin_prefetch(&proj.depths[f]);
    }
    const std::uint32_t i = bins.ids[k];
    const auto& cn = proj.conics[i];
    const auto& col = proj.colors[i];
    Splat<T>& s = out[k - b];
    s = {proj.means2d[i].x(),
         proj.means2d[i].y(),
         cn[0],
         cn[1],
         cn[2],
         proj.opacities[i],
         col[0],
         col[1],
         col[2],
         proj.depths[i],
         T(-1),
         T(-1),
         T(0)};
    // alpha >= 1/255 needs power >= -ln(255 o): inside the ellipse dᵀ C d <= 2 ln(255 o),
    // whose extents are sqrt(2 ln(255 o) Σ_xx), sqrt(2 ln(255 o) Σ_yy) with Σ = C⁻¹.
    // Skipping pixels outside it is exact; the slack only absorbs rounding.
    const T tau = std::log(T(255) * s.opacity);
    const T det = s.ca * s.cc - s.cb * s.cb;
    if (!(tau > T(0))) continue;
    s.min_power = -tau * T(1.0001) - T(1e-4);
    if (!(det > T(0)) || !(s.ca > T(0))) {
      s.ex = s.ey = T(1e30);  // not positive definite: no bound, test every pixel
      continue;
    }
    s.ex = std::sqrt(T(2) * tau * s.cc / det) * T(1.001) + T(0.01);
    s.ey = std::sqrt(T(2) * tau * s.ca / det) * T(1.001) + T(0.01);
  }
}

// The 3DGS compositing constants.
template <class T>
struct Rules {
  static constexpr T kMaxAlpha = T(0.99);
  static constexpr T kMinAlpha = T(1) / T(255);
  static constexpr T kMinTransmittance = T(1e-4);
};

// Gaussian falloff exponent at offset (dx, dy) = mean - pixel.
template <class T>
inline T power_at(const Splat<T>& s, T dx, T dy) {
  return T(-0.5) * (s.ca * dx * dx + s.cc * dy * dy) - s.cb * dx * dy;
}

// exp() for the compositing loops. float: branch-free (so loops over it vectorize), with
// relative error ~1e-7 over the range used (x <= 0); double: std::exp (reference path).
inline double exp_fast(double x) {
  return std::exp(x);
}
inline float exp_fast(float x) {
  x = x < -87.f ? -87.f : (x > 88.f ? 88.f : x);
  const float n = (x * 1.44269504f + 12582912.f) - 12582912.f;  // round(x / ln 2)
  const float r = (x - n * 0.693359375f) + n * 2.12194440e-4f;  // Cody-Waite: x - n ln 2
  float p = 1.f / 5040.f;
  p = p * r + 1.f / 720.f;
  p = p * r + 1.f / 120.f;
  p = p * r + 1.f / 24.f;
  p = p * r + 1.f / 6.f;
  p = p * r + 0.5f;
  p = p * r + 1.f;
  p = p * r + 1.f;
  const std::int32_t bits = (static_cast<std::int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// Tile t's pixel range [x0, x1) x [y0, y1), clipped to the image.
struct PixelRange {
  int x0, y0, x1, y1;
};
inline PixelRange tile_pixels(int tile, int tiles_x, int width, int height) {
  const int tx = tile % tiles_x, ty = tile / tiles_x;
  return {tx * kTileSize, ty * kTileSize, std::min(width, (tx + 1) * kTileSize),
          std::min(height, (ty + 1) * kTileSize)};
}

// ceil(v) and floor(v) + 1, clamped to [a, b] before the int cast (v may be huge).
template <class T>
inline int ceil_in(T v, int a, int b) {
  return v <= T(a) ? a : (v >= T(b) ? b : static_cast<int>(std::ceil(v)));
}
template <class T>
inline int floor1_in(T v, int a, int b) {
  return v < T(a) ? a : (v >= T(b - 1) ? b : static_cast<int>(std::floor(v)) + 1);
}

// The pixels [x0, x1) x [y0, y1) of `pr` inside the splat's alpha >= 1/255 box (empty
// when x1 <= x0 or y1 <= y0).
template <class T>
inline PixelRange clip_box(const PixelRange& pr, const Splat<T>& s) {
  if (s.ex < T(0)) return {0, 0, 0, 0};
  return {ceil_in(s.mx - s.ex, pr.x0, pr.x1), ceil_in(s.my - s.ey, pr.y0, pr.y1),
          floor1_in(s.mx + s.ex, pr.x0, pr.x1), floor1_in(s.my + s.ey, pr.y0, pr.y1)};
}

}  // namespace rmgs::render::cpu::detail
