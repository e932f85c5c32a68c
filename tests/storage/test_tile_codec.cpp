// The viewer's tile codec (storage/tile_codec): round-trip error bounds of every field,
// tile assignment, empty tiles, bytes per Gaussian on the trained donut.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "storage/gaussian_ply.hpp"
#include "storage/tile_codec.hpp"
#include "tile_test_util.hpp"

namespace {

using namespace rmgs::storage;
using namespace rmgs_tile_test;

struct Errors {
  double position = 0, log_scale = 0, angle = 0, colour = 0, sh1 = 0;
};

Errors round_trip_errors(const Gaussians& g, const DecodedTile& d) {
  Errors e;
  EXPECT_EQ(d.means.size(), g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    e.position = std::max(e.position, double((d.means[i] - g.means[i]).cwiseAbs().maxCoeff()));
    e.log_scale =
        std::max(e.log_scale, double((d.log_scales[i] - g.log_scales[i]).cwiseAbs().maxCoeff()));
    e.angle = std::max(e.angle, quaternion_angle(d.rotations[i], g.rotations[i]));
    const float* sh = g.sh_of(i);
    for (int c = 0; c < 3; ++c)
      e.colour = std::max(e.colour,
                          std::abs(d.rgba[i][c] / 255.0 - clamp01(rmgs::map::kShC0 * sh[c] + 0.5)));
    e.colour = std::max(e.colour, std::abs(d.rgba[i][3] / 255.0 - sigmoid(g.opacity_logits[i])));
    if (d.header.has_sh1)
      for (int c = 0; c < 9; ++c)
        e.sh1 = std::max(e.sh1, double(std::abs(d.sh1[i * 9 + c] - sh[3 + c])));
  }
  return e;
}

TEST(TileCodec, RoundTripWithinTheDocumentedBounds) {
  const TileKey key{-1, 2, 0};
  const float s = 8.0f;
  const Gaussians g = random_tile(key, s, 3000, 1, 7);
  const auto frame = encode_tile(key, 42, s, g, {true});
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  EXPECT_EQ(d.header.key, key);
  EXPECT_EQ(d.header.version, 42u);
  EXPECT_EQ(d.header.count, 3000u);
  EXPECT_FLOAT_EQ(d.header.tile_size_m, s);
  ASSERT_TRUE(d.header.has_sh1);
  ASSERT_EQ(d.sh1.size(), 3000u * 9);

  const Errors e = round_trip_errors(g, d);
  const double lrange = d.header.log_scale_max - d.header.log_scale_min;
  std::printf(
      "tile codec errors: position %.4f mm, log-scale %.5f (bound %.5f), angle %.5f "
      "rad, colour %.5f, SH1 %.5f (c1 %.4f)\n",
      e.position * 1e3, e.log_scale, lrange / 510, e.angle, e.colour, e.sh1, d.header.sh1_scale);
  // s / 131070 = 0.061 mm, plus float32 rounding of a mean near 16 m (ulp 1.9e-6 m).
  EXPECT_LE(e.position, s / 131070.0 + 4e-6);
  EXPECT_LE(e.position, 1e-3);
  EXPECT_LE(e.log_scale, lrange / 510 + 1e-6);
  EXPECT_LE(e.angle, 0.005);
  EXPECT_LE(e.colour, 0.5 / 255 + 1e-9);
  EXPECT_LE(e.sh1, d.header.sh1_scale / 254.0 + 1e-6);
  // The bounds are tight enough to mean something: the errors are not all zero.
  EXPECT_GT(e.position, 1e-6);
  EXPECT_GT(e.angle, 1e-5);
}

TEST(TileCodec, WithoutSh1TheFlagIsClearAndThePayloadSmaller) {
  const TileKey key{3, -4, 1};
  const Gaussians g1 = random_tile(key, 8.0f, 200, 1, 3);
  const auto without = quantize_tile(key, 8.0f, g1, nullptr, {false});
  const auto with = quantize_tile(key, 8.0f, g1, nullptr, {true});
  EXPECT_FALSE(without.header.has_sh1);
  EXPECT_EQ(without.payload.size(), 200u * 17);
  EXPECT_EQ(with.payload.size(), 200u * 26);
  // A degree-0 set never carries SH 1, even when asked.
  const Gaussians g0 = random_tile(key, 8.0f, 20, 0, 3);
  const auto frame = encode_tile(key, 1, 8.0f, g0, {true});
  EXPECT_EQ(frame[1], 0);
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  EXPECT_TRUE(d.sh1.empty());
  EXPECT_EQ(to_gaussians(d).sh_degree, 0);
}

TEST(TileCodec, RotationEdgeCases) {
  Gaussians g(0);
  const std::vector<Eigen::Vector4f> qs = {
      {1, 0, 0, 0}, {-1, 0, 0, 0}, {0, 0, 0, 1},        {0.5f, 0.5f, 0.5f, 0.5f},
      {2, 0, 0, 2}, {0, -3, 0, 0}, {0.6f, -0.8f, 0, 0}, {-0.5f, 0.5f, -0.5f, 0.5f}};
  for (const auto& q : qs)
    g.push_back(Eigen::Vector3f(1, 1, 1), Eigen::Vector3f(-3, -3, -3), q, 0);
  const auto frame = encode_tile({0, 0, 0}, 1, 8.0f, g);
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  for (std::size_t i = 0; i < qs.size(); ++i) {
    EXPECT_LE(quaternion_angle(d.rotations[i], qs[i]), 0.005) << "quaternion " << i;
    EXPECT_NEAR(d.rotations[i].norm(), 1.0, 2e-3) << "quaternion " << i;
  }
  // A single isotropic Gaussian: lmin == lmax, decoded exactly.
  EXPECT_EQ(d.header.log_scale_min, -3.0f);
  EXPECT_EQ(d.header.log_scale_max, -3.0f);
  EXPECT_EQ(d.log_scales[0], Eigen::Vector3f(-3, -3, -3));
}

TEST(TileCodec, TileKeyIsTheFloorOfMeanOverSize) {
  EXPECT_EQ(tile_key_of({0, 0, 0}, 8), (TileKey{0, 0, 0}));
  EXPECT_EQ(tile_key_of({7.999f, 8.0f, -0.001f}, 8), (TileKey{0, 1, -1}));
  EXPECT_EQ(tile_key_of({-8.0f, -8.001f, 100.0f}, 8), (TileKey{-1, -2, 12}));
  EXPECT_THROW(tile_key_of({NAN, 0, 0}, 8), std::invalid_argument);
  EXPECT_THROW(tile_key_of({0, 0, 0}, 0), std::invalid_argument);
  EXPECT_THROW(tile_key_of({0, 0, 0}, -1), std::invalid_argument);
  EXPECT_THROW(tile_key_of({1e30f, 0, 0}, 1), std::invalid_argument);
}

TEST(TileCodec, MeansOnTheTileFacesEncode) {
  // k·s belongs to tile k; a mean that rounding puts a hair past (k+1)·s is clamped in.
  Gaussians g(0);
  g.push_back({-8, 16, 0}, {-2, -2, -2}, {1, 0, 0, 0}, 0);
  g.push_back({-1e-6f, 23.9999f, 7.99999f}, {-2, -2, -2}, {1, 0, 0, 0}, 0);
  const auto frame = encode_tile({-1, 2, 0}, 1, 8.0f, g);
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  EXPECT_NEAR((d.means[0] - g.means[0]).norm(), 0, 1e-5);
  EXPECT_NEAR((d.means[1] - g.means[1]).norm(), 0, 2e-4);
}

TEST(TileCodec, EmptyTileRemovesATile) {
  const auto frame = empty_tile_frame({5, 6, -7}, 9, 8.0f);
  EXPECT_GT(frame.size(), kTileHeaderBytes);
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  EXPECT_EQ(d.header.count, 0u);
  EXPECT_EQ(d.header.version, 9u);
  EXPECT_EQ(d.header.key, (TileKey{5, 6, -7}));
  EXPECT_TRUE(d.means.empty());
}

TEST(TileCodec, IndexSubsetEncodesOnlyThoseGaussians) {
  const TileKey key{0, 0, 0};
  const Gaussians g = random_tile(key, 8.0f, 50, 1, 11);
  const std::vector<std::uint32_t> idx = {3, 17, 49};
  const auto q = quantize_tile(key, 8.0f, g, &idx, {true});
  const auto frame = tile_frame(q, 2);
  const DecodedTile d = decode_tile(frame.data(), frame.size());
  ASSERT_EQ(d.header.count, 3u);
  for (std::size_t j = 0; j < idx.size(); ++j)
    EXPECT_LE((d.means[j] - g.means[idx[j]]).norm(), 2e-4);
  const std::vector<std::uint32_t> bad = {50};
  EXPECT_THROW(quantize_tile(key, 8.0f, g, &bad), std::invalid_argument);
}

// Bytes per Gaussian on the wire on a trained map: the donut PLY (degree 0), and the same
// with synthetic SH 1 (the figure of bench_viewer uses both).
TEST(TileCodec, BytesPerGaussianOnTheTrainedDonut) {
  const std::string path = std::string(RMGS_SHARED_DATA) + "/real/splat_ply/donut_3dgs.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const Gaussians g = read_gaussian_ply(path);
  std::map<TileKey, std::vector<std::uint32_t>> tiles;
  const float s = 8.0f;
  for (std::size_t i = 0; i < g.size(); ++i)
    tiles[tile_key_of(g.means[i], s)].push_back(std::uint32_t(i));
  std::size_t bytes = 0, sorted_bytes = 0, count = 0;
  for (const auto& [key, idx] : tiles) {
    const auto frame = tile_frame(quantize_tile(key, s, g, &idx), 1);
    const DecodedTile d = decode_tile(frame.data(), frame.size());
    for (std::size_t j = 0; j < idx.size(); ++j)
      ASSERT_LE((d.means[j] - g.means[idx[j]]).cwiseAbs().maxCoeff(), s / 131070.0 + 4e-6);
    bytes += frame.size();
    count += idx.size();
    // In z order: the same Gaussians, permuted as `order` says.
    const QuantizedTile q = quantize_tile(key, s, g, &idx, {false, kDefaultZstdLevel, true});
    const auto sorted = tile_frame(q, 1);
    const DecodedTile ds = decode_tile(sorted.data(), sorted.size());
    ASSERT_EQ(q.order.size(), idx.size());
    for (std::size_t o = 0; o < idx.size(); ++o)
      ASSERT_LE((ds.means[o] - g.means[idx[q.order[o]]]).cwiseAbs().maxCoeff(),
                s / 131070.0 + 4e-6);
    sorted_bytes += sorted.size();
  }
  ASSERT_EQ(count, g.size());
  const double per = double(bytes) / double(count);
  const double sorted_per = double(sorted_bytes) / double(count);
  std::printf(
      "donut: %zu Gaussians in %zu tiles, %.2f bytes/Gaussian on the wire in file "
      "order, %.2f in z order (17 raw)\n",
      count, tiles.size(), per, sorted_per);
  EXPECT_LT(per, 17.0);        // zstd gains something even in file order
  EXPECT_GT(per, 4.0);         // and is not absurdly good (would mean lost data)
  EXPECT_LT(sorted_per, per);  // z order helps, which is why the publisher uses it
}

}  // namespace
