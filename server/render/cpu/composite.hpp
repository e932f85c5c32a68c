// Internal to the CPU rasterizer: the per-tile Gaussian record shared by the forward and
// backward compositing loops, and the alpha rules both must apply identically.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "render/cpu/projection.hpp"
#include "render/cpu/splat.hpp"
#include "render/cpu/tile_binning.hpp"

namespace rmgs::render::cpu::detail {

// Copies the packed splats of tile `tile`'s list, in list order, to the front of `out`, so
// the pixel loops stream through memory, and returns their number. `out` only grows: a
// resize to each tile's length would zero-fill the growth again and again.
template <class T>
int gather_tile(const std::vector<Splat<T>>& packed, const TileBins& bins, int tile,
                std::vector<Splat<T>>& out) {
  const std::uint32_t b = bins.tile_offsets[tile], e = bins.tile_offsets[tile + 1];
  if (out.size() < e - b) out.resize(std::max<std::size_t>(e - b, 2 * out.size()));
  Splat<T>* dst = out.data();
  constexpr std::uint32_t kAhead = 32;  // entries: their Gaussians are scattered in memory
  for (std::uint32_t k = b; k < e; ++k) {
    if (k + kAhead < e) __builtin_prefetch(&packed[bins.ids[k + kAhead]]);
    dst[k - b] = packed[bins.ids[k]];
  }
  return static_cast<int>(e - b);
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
// relative error < 3e-7 over the range used (x <= 0: the degree-6 Taylor polynomial on
// |r| <= ln2/2 leaves r^7/7! < 1.3e-7); double: std::exp (reference path).
inline double exp_fast(double x) {
  return std::exp(x);
}
inline float exp_fast(float x) {
  x = x < -87.f ? -87.f : (x > 88.f ? 88.f : x);
  const float n = (x * 1.44269504f + 12582912.f) - 12582912.f;  // round(x / ln 2)
  const float r = (x - n * 0.693359375f) + n * 2.12194440e-4f;  // Cody-Waite: x - n ln 2
  float p = 1.f / 720.f;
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

// ceil(v) and floor(v) + 1, clamped to [a, b] (in T before the int cast: v may be huge).
// Branch-free: clamping first gives the same result (ceil(a) = a, floor(b - 1) + 1 = b)
// and spares the kernels a mispredicted branch per box side. Rounded by truncating and
// correcting by one, exact once clamped to int range: std::ceil and std::floor are calls
// to ceilf and floorf in the baseline x86-64 build (no SSE4.1), four per splat and tile.
template <class T>
inline int ceil_in(T v, int a, int b) {
  const T c = std::min(std::max(v, T(a)), T(b));
  const int t = static_cast<int>(c);  // toward zero
  return t + (c > T(t));
}
template <class T>
inline int floor1_in(T v, int a, int b) {
  const T c = std::min(std::max(v, T(a - 1)), T(b - 1));
  const int t = static_cast<int>(c);
  return t - (c < T(t)) + 1;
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
