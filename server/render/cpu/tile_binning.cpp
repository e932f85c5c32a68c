#include "render/cpu/tile_binning.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>

#include "render/cpu/huge_pages.hpp"
#include "render/cpu/projection.hpp"

namespace rmgs::render::cpu {

namespace {

// The visible Gaussians (radius > 0) front to back, ties by index. Sorting once here makes
// every tile's list come out in depth order from the fill below, with no per-tile sort.
// float: a stable LSD radix sort of the depth bits, parallel (positive floats order as their
// bits; the near plane keeps visible depths > 0); double (tests only): a comparison sort.
void depth_order(const std::vector<int>& radii, const std::vector<float>& depths, BinScratch& sc) {
  std::vector<std::uint32_t>& ids = sc.order;
  std::vector<std::uint32_t>&tmp = sc.ids_tmp, &keys = sc.keys, &ktmp = sc.keys_tmp;
  ids.clear();
  for (std::size_t i = 0; i < radii.size(); ++i)
    if (radii[i] > 0) ids.push_back(static_cast<std::uint32_t>(i));
  keys.resize(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const float d = depths[ids[k]] > 0.f ? depths[ids[k]] : 0.f;
    std::memcpy(&keys[k], &d, sizeof d);
  }
  tmp.resize(ids.size());
  ktmp.resize(ids.size());
  // Each pass: chunks count their digits in parallel, then scatter in parallel, chunk c
  // after the entries of chunks < c within each digit: the same stable order as a serial
  // pass, whatever the thread count.
  constexpr int kBits = 11, kBuckets = 1 << kBits;
  const std::size_t nv = ids.size();
  const std::size_t chunks = std::clamp<std::size_t>(nv / 32768, 1, 16);
  const std::size_t per = (nv + chunks - 1) / chunks;
  std::vector<std::uint32_t>& hist = sc.histogram;
  hist.resize(chunks * kBuckets);
  for (int shift = 0; shift < 32; shift += kBits) {
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
      std::uint32_t* h = hist.data() + c * kBuckets;
      std::fill_n(h, kBuckets, 0u);
      for (std::size_t k = c * per, end = std::min(nv, k + per); k < end; ++k)
        ++h[(keys[k] >> shift) & (kBuckets - 1)];
    });
    std::uint32_t acc = 0;
    for (int b = 0; b < kBuckets; ++b)
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::uint32_t t = hist[c * kBuckets + b];
        hist[c * kBuckets + b] = acc;
        acc += t;
      }
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
      std::uint32_t* cursor = hist.data() + c * kBuckets;
      for (std::size_t k = c * per, end = std::min(nv, k + per); k < end; ++k) {
        const std::uint32_t e = cursor[(keys[k] >> shift) & (kBuckets - 1)]++;
        tmp[e] = ids[k];
        ktmp[e] = keys[k];
      }
    });
    ids.swap(tmp);
    keys.swap(ktmp);
  }
}

void depth_order(const std::vector<int>& radii, const std::vector<double>& depths, BinScratch& sc) {
  std::vector<std::uint32_t>& ids = sc.order;
  ids.clear();
  for (std::size_t i = 0; i < radii.size(); ++i)
    if (radii[i] > 0) ids.push_back(static_cast<std::uint32_t>(i));
  std::sort(ids.begin(), ids.end(), [&](std::uint32_t a, std::uint32_t b) {
    return depths[a] < depths[b] || (depths[a] == depths[b] && a < b);
  });
}

}  // namespace

template <class T>
void bin_tiles(const ProjectedT<T>& proj, int width, int height, TileBins& bins,
               BinScratch* scratch) {
  BinScratch local;
  BinScratch& sc = scratch ? *scratch : local;
  const auto& radii = proj.radii;
  const std::size_t n = proj.size();
  bins.tiles_x = (width + kTileSize - 1) / kTileSize;
  bins.tiles_y = (height + kTileSize - 1) / kTileSize;
  const int num_tiles = bins.num_tiles();

  std::vector<TileRect>& rects = sc.rects;
  detail::reserve_huge(rects, n);
  rects.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    if (radii[i] <= 0 || !(proj.extents[i][0] >= T(0))) {
      rects[i] = TileRect{};  // the scratch holds the last call's rects
      return;
    }
    const T r = T(radii[i]);
    rects[i] = tile_rect(proj.means2d[i].x(), proj.means2d[i].y(), std::min(r, proj.extents[i][0]),
                         std::min(r, proj.extents[i][1]), bins.tiles_x, bins.tiles_y);
  });
  depth_order(radii, proj.depths, sc);
  const std::vector<std::uint32_t>& order = sc.order;
  const std::size_t nv = order.size();

  // Chunks of the depth order count and fill in parallel; each chunk writes, per tile,
  // after the entries of all earlier chunks, so the result equals a serial fill in depth
  // order whatever the chunking or thread count.
  constexpr std::size_t kChunk = 4096;
  constexpr std::size_t kAhead = 16;  // entries of prefetch distance
  const std::size_t chunks = (nv + kChunk - 1) / kChunk;
  std::vector<std::uint32_t>& counts = sc.counts;  // [chunk][tile]
  counts.assign(chunks * num_tiles, 0);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* cnt = counts.data() + c * num_tiles;
    const std::size_t end = std::min(nv, (c + 1) * kChunk);
    for (std::size_t k = c * kChunk; k < end; ++k) {
      // The depth order visits rects at random: start the misses early.
      if (k + kAhead < end) __builtin_prefetch(&rects[order[k + kAhead]]);
      const TileRect& r = rects[order[k]];
      for (int ty = r.y0; ty < r.y1; ++ty)
        for (int tx = r.x0; tx < r.x1; ++tx)
          ++cnt[ty * bins.tiles_x + tx];
    }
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
    const std::size_t end = std::min(nv, (c + 1) * kChunk);
    for (std::size_t k = c * kChunk; k < end; ++k) {
      if (k + kAhead < end) {
        __builtin_prefetch(&rects[order[k + kAhead]]);
        __builtin_prefetch(&bins.gaussian_offsets[order[k + kAhead]]);
      }
      const std::uint32_t i = order[k];
      const TileRect& r = rects[i];
      std::uint32_t slot = bins.gaussian_offsets[i];
      for (int ty = r.y0; ty < r.y1; ++ty)
        for (int tx = r.x0; tx < r.x1; ++tx) {
          const std::uint32_t e = cursor[ty * bins.tiles_x + tx]++;
          bins.ids[e] = i;
          bins.slots[e] = slot++;
        }
    }
  });
}

template void bin_tiles<float>(const ProjectedT<float>&, int, int, TileBins&, BinScratch*);
template void bin_tiles<double>(const ProjectedT<double>&, int, int, TileBins&, BinScratch*);

}  // namespace rmgs::render::cpu
