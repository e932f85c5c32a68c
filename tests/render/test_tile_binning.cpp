// bin_tiles against a direct construction of its lists, on enough Gaussians that the
// parallel depth sort and fill run in several chunks, with depth ties and culled entries.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <random>
#include <tuple>

#include "render/cpu/projection.hpp"
#include "render/cpu/tile_binning.hpp"

namespace rmgs::render::cpu {
namespace {

ProjectedT<float> random_projection(std::size_t n, int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-40.f, width + 40.f), v(-40.f, height + 40.f);
  std::uniform_real_distribution<float> extent(0.5f, 30.f);
  std::uniform_int_distribution<int> depth_step(1, 400), radius(0, 40);
  ProjectedT<float> p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.means2d[i] = {u(rng), v(rng)};
    p.radii[i] = radius(rng);  // ~1 in 40 culled (radius 0)
    // Few distinct depths: many ties, which must come out in index order.
    p.depths[i] = 0.25f * float(depth_step(rng));
    p.extents[i] = {extent(rng), extent(rng), -10.f};
    if (i % 97 == 0) p.extents[i][0] = -1.f;  // reaches no pixel
  }
  return p;
}

// The lists by definition: every Gaussian whose rect covers the tile, by (depth, index).
std::vector<std::vector<std::uint32_t>> expected_lists(const ProjectedT<float>& p, int tiles_x,
                                                       int tiles_y) {
  std::vector<std::uint32_t> order;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.radii[i] > 0 && p.extents[i][0] >= 0.f) order.push_back(std::uint32_t(i));
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return std::tie(p.depths[a], a) < std::tie(p.depths[b], b);
  });
  std::vector<std::vector<std::uint32_t>> lists(std::size_t(tiles_x) * tiles_y);
  for (std::uint32_t i : order) {
    const float r = float(p.radii[i]);
    const TileRect rect =
        tile_rect(p.means2d[i].x(), p.means2d[i].y(), std::min(r, p.extents[i][0]),
                  std::min(r, p.extents[i][1]), tiles_x, tiles_y);
    for (int ty = rect.y0; ty < rect.y1; ++ty)
      for (int tx = rect.x0; tx < rect.x1; ++tx)
        lists[std::size_t(ty) * tiles_x + tx].push_back(i);
  }
  return lists;
}

void expect_bins(const TileBins& bins, const ProjectedT<float>& p) {
  const auto lists = expected_lists(p, bins.tiles_x, bins.tiles_y);
  ASSERT_EQ(bins.tile_offsets.size(), lists.size() + 1);
  std::size_t total = 0;
  for (std::size_t t = 0; t < lists.size(); ++t) {
    const std::vector<std::uint32_t> got(bins.ids.begin() + bins.tile_offsets[t],
                                         bins.ids.begin() + bins.tile_offsets[t + 1]);
    ASSERT_EQ(got, lists[t]) << "tile " << t;
    total += got.size();
  }
  ASSERT_EQ(bins.num_entries(), total);
  // Slots: each Gaussian's entries, in tile order, at [gaussian_offsets[i], ...[i + 1]).
  std::vector<std::uint32_t> next(bins.gaussian_offsets.begin(), bins.gaussian_offsets.end() - 1);
  for (std::size_t e = 0; e < bins.num_entries(); ++e)
    ASSERT_EQ(bins.slots[e], next[bins.ids[e]]++) << "entry " << e;
  for (std::size_t i = 0; i < p.size(); ++i)
    ASSERT_EQ(next[i], bins.gaussian_offsets[i + 1]) << "Gaussian " << i;
}

TEST(TileBinning, ListsAreCompleteAndDepthOrderedForAnyThreadCount) {
  const int w = 333, h = 250;  // not multiples of 16
  const ProjectedT<float> p = random_projection(120000, w, h, 7);
  TileBins bins;
  BinScratch scratch;
  bin_tiles(p, w, h, bins, &scratch);
  expect_bins(bins, p);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    TileBins serial;
    bin_tiles(p, w, h, serial);
    EXPECT_EQ(serial.ids, bins.ids);
    EXPECT_EQ(serial.slots, bins.slots);
  }
  // Reused scratch with fewer Gaussians: nothing of the last call leaks into this one.
  const ProjectedT<float> q = random_projection(5000, w, h, 8);
  bin_tiles(q, w, h, bins, &scratch);
  expect_bins(bins, q);
}

}  // namespace
}  // namespace rmgs::render::cpu
