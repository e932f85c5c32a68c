// 16x16 screen tiles and the per-tile lists of the Gaussians that overlap them.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace rmgs::render::cpu {

constexpr int kTileSize = 16;  // pixels, as in 3DGS

// Tiles [x0, x1) x [y0, y1) that hold a pixel centre within the box mean ± radius.
struct TileRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  int count() const { return empty() ? 0 : (x1 - x0) * (y1 - y0); }
};

template <class T>
inline TileRect tile_rect(T u, T v, T rx, T ry, int tiles_x, int tiles_y) {
  const auto clampi = [](int a, int hi) { return a < 0 ? 0 : (a > hi ? hi : a); };
  // floor() of a huge value would overflow int: clamp in T first.
  const auto tile_of = [](T p) {
    const T t = std::floor(p / T(kTileSize));
    return t < T(-1) ? -1 : (t > T(1 << 20) ? (1 << 20) : static_cast<int>(t));
  };
  TileRect r;
  r.x0 = clampi(tile_of(u - rx), tiles_x);
  r.x1 = clampi(tile_of(u + rx) + 1, tiles_x);
  r.y0 = clampi(tile_of(v - ry), tiles_y);
  r.y1 = clampi(tile_of(v + ry) + 1, tiles_y);
  return r;
}
template <class T>
inline TileRect tile_rect(T u, T v, int radius, int tiles_x, int tiles_y) {
  return tile_rect(u, v, T(radius), T(radius), tiles_x, tiles_y);
}

// Per-tile lists in compressed form. Each (tile, Gaussian) overlap is an "entry"; entries
// of tile t are [tile_offsets[t], tile_offsets[t + 1]), sorted front to back by depth
// (ties by Gaussian index). Each entry also has a "slot" in Gaussian-major order:
// the slots of Gaussian i are [gaussian_offsets[i], gaussian_offsets[i + 1]) in tile
// order, which gives the backward pass a fixed-order per-Gaussian reduction.
struct TileBins {
  int tiles_x = 0, tiles_y = 0;
  std::vector<std::uint32_t> tile_offsets;      // tiles + 1
  std::vector<std::uint32_t> ids;               // Gaussian index per entry
  std::vector<std::uint32_t> slots;             // Gaussian-major slot per entry
  std::vector<std::uint32_t> gaussian_offsets;  // Gaussians + 1

  int num_tiles() const { return tiles_x * tiles_y; }
  std::size_t num_entries() const { return ids.size(); }
};

template <class T>
struct ProjectedT;

// Working memory of bin_tiles(), kept by a caller that bins repeatedly so the next call
// reuses it instead of faulting in fresh pages.
struct BinScratch {
  std::vector<TileRect> rects;                // per Gaussian
  std::vector<std::uint32_t> order, ids_tmp;  // visible Gaussians in depth order
  std::vector<std::uint32_t> keys, keys_tmp;  // their depth bits
  std::vector<std::uint32_t> counts;          // [chunk][tile]
  std::vector<std::uint32_t> histogram;       // [chunk][digit] of the depth sort
};

// Builds the bins of projected Gaussians (radius 0 = culled). A Gaussian is binned to the
// tiles of its 3-sigma box cut to its alpha >= 1/255 box (ProjectedT::extents): the tiles
// it can reach a pixel of, often far fewer than the 3-sigma square's.
template <class T>
void bin_tiles(const ProjectedT<T>& proj, int width, int height, TileBins& bins,
               BinScratch* scratch = nullptr);

}  // namespace rmgs::render::cpu
