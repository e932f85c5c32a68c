// Mask erosion: square and disk shapes against a brute-force reference, borders, radius 0.
#include <gtest/gtest.h>

#include <random>

#include "render/image_view.hpp"

namespace rmgs::render {
namespace {

// Brute force: p survives iff every element offset lands inside the image and the mask.
std::vector<std::uint8_t> brute_erode(const std::vector<std::uint8_t>& m, int W, int H, int r,
                                      Structuring s) {
  std::vector<std::uint8_t> out(W * H, 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      bool keep = true;
      for (int dy = -r; dy <= r && keep; ++dy)
        for (int dx = -r; dx <= r && keep; ++dx) {
          if (s == Structuring::kDisk && dx * dx + dy * dy > r * r) continue;
          const int uu = u + dx, vv = v + dy;
          keep = uu >= 0 && vv >= 0 && uu < W && vv < H && (m.empty() || m[vv * W + uu]);
        }
      out[v * W + u] = keep;
    }
  return out;
}

TEST(MaskErode, RectangleBySquareShrinksByR) {
  const int W = 30, H = 20, r = 3;
  std::vector<std::uint8_t> m(W * H, 0);
  for (int v = 4; v < 15; ++v)
    for (int u = 5; u < 25; ++u)
      m[v * W + u] = 7;
  const auto e = erode_mask({m, W, H}, r, Structuring::kSquare);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const bool expect = v >= 4 + r && v < 15 - r && u >= 5 + r && u < 25 - r;
      EXPECT_EQ(e[v * W + u], expect ? 1 : 0) << u << "," << v;
    }
  // The disk of radius r also removes exactly r from an axis-aligned rectangle.
  EXPECT_EQ(erode_mask({m, W, H}, r, Structuring::kDisk), e);
}

TEST(MaskErode, DiskByDiskGivesSmallerDisk) {
  const int W = 41, H = 41, R = 15, r = 4;
  std::vector<std::uint8_t> m(W * H, 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      m[v * W + u] = (u - 20) * (u - 20) + (v - 20) * (v - 20) <= R * R;
  const auto e = erode_mask({m, W, H}, r, Structuring::kDisk);
  EXPECT_EQ(e, brute_erode(m, W, H, r, Structuring::kDisk));
  int area = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      area += e[v * W + u];
      const int d2 = (u - 20) * (u - 20) + (v - 20) * (v - 20);
      if (d2 <= (R - r - 1) * (R - r - 1)) {
        EXPECT_EQ(e[v * W + u], 1);  // well inside
      }
      if (d2 > R * R) {
        EXPECT_EQ(e[v * W + u], 0);
      }
    }
  EXPECT_NEAR(area, 3.14159 * (R - r) * (R - r), 0.15 * 3.14159 * (R - r) * (R - r));
}

TEST(MaskErode, FullMaskErodesFromBorders) {
  const int W = 12, H = 9, r = 2;
  for (const auto s : {Structuring::kSquare, Structuring::kDisk}) {
    const auto e = erode_mask({}, r, s);  // empty view: also "all pixels", but 0x0
    EXPECT_TRUE(e.empty());
    const std::vector<std::uint8_t> full(W * H, 1);
    const auto f = erode_mask({full, W, H}, r, s);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u)
        EXPECT_EQ(f[v * W + u], (u >= r && u < W - r && v >= r && v < H - r) ? 1 : 0);
    // A radius that does not fit leaves nothing.
    EXPECT_EQ(erode_mask({full, W, H}, 5, s), std::vector<std::uint8_t>(W * H, 0));
  }
  // A null-data view with a size means all pixels.
  const auto n = erode_mask(MaskView(nullptr, W, H), 1, Structuring::kSquare);
  EXPECT_EQ(n, brute_erode({}, W, H, 1, Structuring::kSquare));
}

TEST(MaskErode, RandomMasksMatchBruteForce) {
  std::mt19937 rng(7);
  std::bernoulli_distribution in(0.9);
  for (int trial = 0; trial < 6; ++trial) {
    const int W = 17 + 5 * trial, H = 13 + 3 * trial;
    std::vector<std::uint8_t> m(W * H);
    for (auto& x : m)
      x = in(rng);
    for (int r = 0; r <= 3; ++r)
      for (const auto s : {Structuring::kSquare, Structuring::kDisk})
        EXPECT_EQ(erode_mask({m, W, H}, r, s), brute_erode(m, W, H, r, s))
            << "trial " << trial << " r " << r << " disk " << (s == Structuring::kDisk);
  }
}

}  // namespace
}  // namespace rmgs::render
