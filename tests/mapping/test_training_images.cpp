#include "mapping/training_images.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

namespace rmgs::mapping {
namespace {

TEST(ResizeRgb8, ConstantImageStaysConstant) {
  const int w = 30, h = 20;
  std::vector<std::uint8_t> rgb(std::size_t(w) * h * 3);
  for (std::size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = 17;
    rgb[i + 1] = 128;
    rgb[i + 2] = 250;
  }
  for (const auto& [w2, h2] : {std::pair{15, 10}, std::pair{7, 5}, std::pair{45, 31}}) {
    const auto out = resize_rgb8(rgb, w, h, w2, h2);
    ASSERT_EQ(out.size(), std::size_t(w2) * h2 * 3);
    for (std::size_t i = 0; i < out.size(); i += 3) {
      EXPECT_EQ(out[i], 17) << w2 << "x" << h2;
      EXPECT_EQ(out[i + 1], 128) << w2 << "x" << h2;
      EXPECT_EQ(out[i + 2], 250) << w2 << "x" << h2;
    }
  }
}

TEST(ResizeRgb8, ExactHalvingIsTheTwoByTwoBlockMean) {
  const int w = 16, h = 12;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> u(0, 255);
  std::vector<std::uint8_t> rgb(std::size_t(w) * h * 3);
  for (auto& v : rgb)
    v = std::uint8_t(u(rng));
  const auto out = resize_rgb8(rgb, w, h, w / 2, h / 2);
  ASSERT_EQ(out.size(), std::size_t(w / 2) * (h / 2) * 3);
  for (int y = 0; y < h / 2; ++y)
    for (int x = 0; x < w / 2; ++x)
      for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx)
            sum += rgb[(std::size_t(2 * y + dy) * w + (2 * x + dx)) * 3 + c];
        const double got = out[(std::size_t(y) * (w / 2) + x) * 3 + c];
        EXPECT_LE(std::abs(got - sum / 4), 0.5) << x << "," << y << " channel " << c;
      }
}

TEST(ResizeRgb8, EvenBlockSumsAreExactAndChannelsStayApart) {
  // 4 x 2 → 2 x 1: block means 10 / 20 / 30 (left) and 100 / 0 / 255 (right).
  const std::vector<std::uint8_t> rgb = {
      8,  20, 30, 12, 20, 30, 100, 0, 255, 100, 0, 255,  // row 0
      12, 20, 30, 8,  20, 30, 100, 0, 255, 100, 0, 255,  // row 1
  };
  const auto out = resize_rgb8(rgb, 4, 2, 2, 1);
  EXPECT_EQ(out, (std::vector<std::uint8_t>{10, 20, 30, 100, 0, 255}));
}

TEST(ResizeRgb8, EqualSizeCopiesAndBadSizesThrow) {
  const std::vector<std::uint8_t> rgb = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(resize_rgb8(rgb, 2, 1, 2, 1), rgb);
  EXPECT_THROW(resize_rgb8(rgb, 3, 1, 1, 1), std::invalid_argument);
  EXPECT_THROW(resize_rgb8(rgb, 2, 1, 0, 1), std::invalid_argument);
  EXPECT_THROW(resize_rgb8(rgb, 2, 1, 1, -1), std::invalid_argument);
  EXPECT_THROW(resize_rgb8({}, 0, 0, 1, 1), std::invalid_argument);
}

TEST(ResizeDepthNearest, KeepsTheSmallestReturnPerBlockAndZeroWhenNone) {
  // 4 x 4 → 2 x 2 blocks: {5, 0, 3, 7} → 3; {0, 0, 0, 0} → 0; {0, 9, 0, 0} → 9;
  // {2.5, 2.5, 8, 1.25} → 1.25.
  const std::vector<float> d = {
      5, 0, 0,    0,      //
      3, 7, 0,    0,      //
      0, 9, 2.5f, 2.5f,   //
      0, 0, 8,    1.25f,  //
  };
  const auto out = resize_depth_nearest(d, 4, 4, 2, 2);
  EXPECT_EQ(out, (std::vector<float>{3, 0, 9, 1.25f}));
}

TEST(ResizeDepthNearest, NonIntegerRatiosCoverEverySourcePixel) {
  // 5 x 3 → 2 x 2 with a single return: it must reach the block that covers it.
  for (int sy = 0; sy < 3; ++sy)
    for (int sx = 0; sx < 5; ++sx) {
      std::vector<float> d(15, 0.f);
      d[std::size_t(sy) * 5 + sx] = 4.f;
      const auto out = resize_depth_nearest(d, 5, 3, 2, 2);
      int hits = 0;
      for (int y2 = 0; y2 < 2; ++y2)
        for (int x2 = 0; x2 < 2; ++x2) {
          const float v = out[std::size_t(y2) * 2 + x2];
          EXPECT_TRUE(v == 0.f || v == 4.f);
          if (v != 4.f) continue;
          ++hits;
          // The target pixel holding it covers the source pixel's position.
          EXPECT_LE(std::abs((x2 + 0.5) * 2.5 - (sx + 0.5)), 1.25 + 0.5) << sx << "," << sy;
          EXPECT_LE(std::abs((y2 + 0.5) * 1.5 - (sy + 0.5)), 0.75 + 0.5) << sx << "," << sy;
        }
      EXPECT_EQ(hits, 1) << "source pixel " << sx << "," << sy;
    }
}

TEST(ResizeDepthNearest, EqualSizeCopiesAndBadSizesThrow) {
  const std::vector<float> d = {1, 0, 2, 3};
  EXPECT_EQ(resize_depth_nearest(d, 2, 2, 2, 2), d);
  EXPECT_THROW(resize_depth_nearest(d, 3, 2, 1, 1), std::invalid_argument);
  EXPECT_THROW(resize_depth_nearest(d, 2, 2, 0, 1), std::invalid_argument);
  EXPECT_THROW(resize_depth_nearest(d, 0, 4, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::mapping
