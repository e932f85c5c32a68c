#include "render/cpu/tile_binning.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>

#include "render/cpu/huge_pages.hpp"

namespace rmgs::render::cpu {

template <class T>
void bin_tiles(const std::vector<Eigen::Matrix<T, 2, 1>>& means2d, const std::vector<int>& radii,
               const std::vector<T>& depths, int width, int height, TileBins& bins) {
  const std::size_t n = means2d.size();
  bins.tiles_x = (width + kTileSize - 1) / kTileSize;
  bins.tiles_y = (height + kTileSize - 1) / kTileSize;
  const int num_tiles = bins.num_tiles();

  std::vector<TileRect> rects;
  detail::reserve_huge(rects, n);
  rects.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    if (radii[i] > 0)
      rects[i] = tile_rect(means2d[i].x(), means2d[i].y(), radii[i], bins.tiles_x, bins.tiles_y);
  });

  // Chunks of Gaussians count and fill in parallel; each chunk writes, per tile, after
  // the entries of all earlier chunks, so the result equals a serial fill in Gaussian
  // order (each tile's list sorted by index) whatever the chunking or thread count.
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::uint32_t> counts(chunks * num_tiles, 0);  // [chunk][tile]
  std::vector<std::uint32_t> chunk_entries(chunks + 1, 0);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* cnt = counts.data() + c * num_tiles;
    std::uint32_t total = 0;
    for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      const TileRect& r = rects[i];
      total += r.count();
      for (int ty = r.y0; ty < r.y1; ++ty)
        for (int tx = r.x0; tx < r.x1; ++tx)
          ++cnt[ty * bins.tiles_x + tx];
    }
    chunk_entries[c + 1] = total;
  });
  bins.gaussian_offsets.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    bins.gaussian_offsets[i + 1] = bins.gaussian_offsets[i] + rects[i].count();
  // Turn counts into write cursors: tile-major, then chunk order.
  bins.tile_offsets.assign(num_tiles + 1, 0);
  std::uint32_t acc = 0;
  for (int t = 0; t < num_tiles; ++t) {
    bins.tile_offsets[t] = acc;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::uint32_t k = counts[c * num_tiles + t];
      counts[c * num_tiles + t] = acc;
      acc += k;
    }
  }
  bins.tile_offsets[num_tiles] = acc;

  const std::size_t m = bins.gaussian_offsets[n];
  detail::reserve_huge(bins.ids, m);
  detail::reserve_huge(bins.slots, m);
  bins.ids.resize(m);
  bins.slots.resize(m);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* cursor = counts.data() + c * num_tiles;
    for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      const TileRect& r = rects[i];
      std::uint32_t slot = bins.gaussian_offsets[i];
      for (int ty = r.y0; ty < r.y1; ++ty)
        for (int tx = r.x0; tx < r.x1; ++tx) {
          const std::uint32_t e = cursor[ty * bins.tiles_x + tx]++;
          bins.ids[e] = static_cast<std::uint32_t>(i);
          bins.slots[e] = slot++;
        }
    }
  });

  struct Key {
    T depth;
    std::uint32_t id, slot;
  };
  tbb::parallel_for(0, num_tiles, [&](int t) {
    const std::uint32_t b = bins.tile_offsets[t], e = bins.tile_offsets[t + 1];
    if (e - b < 2) return;
    std::vector<Key> keys(e - b);
    for (std::uint32_t k = b; k < e; ++k)
      keys[k - b] = {depths[bins.ids[k]], bins.ids[k], bins.slots[k]};
    std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& c) {
      return a.depth < c.depth || (a.depth == c.depth && a.id < c.id);
    });
    for (std::uint32_t k = b; k < e; ++k) {
      bins.ids[k] = keys[k - b].id;
      bins.slots[k] = keys[k - b].slot;
    }
  });
}

template void bin_tiles<float>(const std::vector<Eigen::Matrix<float, 2, 1>>&,
                               const std::vector<int>&, const std::vector<float>&, int, int,
                               TileBins&);
template void bin_tiles<double>(const std::vector<Eigen::Matrix<double, 2, 1>>&,
                                const std::vector<int>&, const std::vector<double>&, int, int,
                                TileBins&);

}  // namespace rmgs::render::cpu
