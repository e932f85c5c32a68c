// The Gaussian blob of the map store (gaussian_blob.hpp): exact round trips at every SH
// degree, the header, every kind of damage reported as core::InputError, and the
// compression ratio (printed, not asserted).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "map_store_test_util.hpp"
#include "storage/gaussian_blob.hpp"
#include "storage/keyframe_codec.hpp"
#include "storage/zstd_codec.hpp"

using namespace rmgs_store_test;
using rmgs::core::InputError;
using namespace rmgs::storage;

namespace {

std::string decode_error(std::vector<std::uint8_t> blob) {
  try {
    decode_gaussian_blob(blob);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(GaussianBlob, RoundTripIsExactAtEveryDegree) {
  for (int degree = 0; degree <= 3; ++degree) {
    for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(257)}) {
      const Gaussians g = random_gaussians(degree, n, 7u + degree);
      const std::vector<std::uint8_t> blob = encode_gaussian_blob(g);
      const GaussianBlobInfo info = inspect_gaussian_blob(blob.data(), blob.size());
      EXPECT_EQ(info.version, 1);
      EXPECT_EQ(info.sh_degree, degree);
      EXPECT_EQ(info.count, n);
      EXPECT_EQ(info.compressed_bytes + kGaussianBlobHeaderBytes, blob.size());
      EXPECT_TRUE(same_gaussians(g, decode_gaussian_blob(blob)))
          << "degree " << degree << " n " << n;
    }
  }
}

TEST(GaussianBlob, SpecialFloatsSurviveBitExactly) {
  Gaussians g(1);
  const float tiny = std::numeric_limits<float>::denorm_min();
  std::vector<float> sh(12, -0.0f);
  sh[5] = tiny;
  g.push_back({-0.0f, tiny, std::numeric_limits<float>::max()}, {-1e-30f, 0, 1},
              {0.0f, 0.0f, 0.0f, -1.0f}, std::numeric_limits<float>::lowest(), sh);
  EXPECT_TRUE(same_gaussians(g, decode_gaussian_blob(encode_gaussian_blob(g))));
}

TEST(GaussianBlob, EncodeRejectsBadInput) {
  Gaussians g = random_gaussians(2, 5, 1);
  g.means[3].y() = std::numeric_limits<float>::quiet_NaN();
  try {
    encode_gaussian_blob(g);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Gaussian 3 has a non-finite mean");
  }
  Gaussians h = random_gaussians(1, 5, 1);
  h.sh.pop_back();
  EXPECT_THROW(encode_gaussian_blob(h), std::invalid_argument);
  Gaussians d = random_gaussians(0, 2, 1);
  d.sh_degree = 4;
  EXPECT_THROW(encode_gaussian_blob(d), std::invalid_argument);
}

TEST(GaussianBlob, DamageIsReportedWithTheProblem) {
  const std::vector<std::uint8_t> good = encode_gaussian_blob(random_gaussians(3, 100, 3));
  EXPECT_NE(decode_error({good.begin(), good.begin() + 10}).find("shorter than its 24-byte header"),
            std::string::npos);
  auto b = good;
  b[0] = 'X';
  EXPECT_NE(decode_error(b).find("bad magic"), std::string::npos);
  b = good;
  b[4] = 9;
  EXPECT_NE(decode_error(b).find("format version 9, this build reads version 1"),
            std::string::npos);
  b = good;
  b[6] = 5;
  EXPECT_NE(decode_error(b).find("SH degree 5"), std::string::npos);
  b = good;
  b[7] = 3;
  EXPECT_NE(decode_error(b).find("unknown flags"), std::string::npos);
  b = good;
  b[8] = static_cast<std::uint8_t>(b[8] + 1);  // count 101
  EXPECT_NE(decode_error(b).find("expected"), std::string::npos) << decode_error(b);
  b = good;
  b.pop_back();  // truncated
  EXPECT_NE(decode_error(b).find("compressed bytes, the blob holds"), std::string::npos);
  // A flipped bit in the payload: zstd's checksum or its block decoder notices.
  for (std::size_t at : {good.size() / 2, good.size() - 2, kGaussianBlobHeaderBytes + 20}) {
    b = good;
    b[at] ^= 0x10;
    const std::string err = decode_error(b);
    EXPECT_NE(err, "(no error)") << "flip at " << at;
    EXPECT_TRUE(err.find("zstd") != std::string::npos ||
                err.find("non-finite") != std::string::npos)
        << err;
  }
}

TEST(GaussianBlob, ByteShuffleIsAPermutation) {
  std::vector<std::uint8_t> in(4 * 5), mid(in.size()), out(in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    in[i] = static_cast<std::uint8_t>(i);
  shuffle_bytes(in.data(), 5, 4, mid.data());
  EXPECT_EQ(mid[1], 4);  // byte 0 of value 1
  EXPECT_EQ(mid[5], 1);  // byte 1 of value 0
  unshuffle_bytes(mid.data(), 5, 4, out.data());
  EXPECT_EQ(in, out);
}

TEST(KeyframeCodec, DepthIsExactAndDamageIsReported) {
  const Keyframe k = make_keyframe(3, 0);
  const std::vector<std::uint8_t> z = encode_depth(k.depth);
  EXPECT_EQ(decode_depth(z, k.pixels()), k.depth);
  EXPECT_THROW(decode_depth(z, k.pixels() + 1), InputError);
  auto bad = z;
  bad[bad.size() / 2] ^= 0x40;
  EXPECT_THROW(decode_depth(bad, k.pixels()), InputError);
}

TEST(KeyframeCodec, PngIsExactJpegIsClose) {
  const Keyframe k = make_keyframe(5, 1, 64, 48);
  const auto png = encode_rgb_image(k.rgb, k.width, k.height, ImageCodec::kPng);
  EXPECT_EQ(decode_rgb_image(png, k.width, k.height, ImageCodec::kPng), k.rgb);
  const auto jpg = encode_rgb_image(k.rgb, k.width, k.height, ImageCodec::kJpeg, 95);
  const auto back = decode_rgb_image(jpg, k.width, k.height, ImageCodec::kJpeg);
  ASSERT_EQ(back.size(), k.rgb.size());
  double sum = 0;
  for (std::size_t i = 0; i < back.size(); ++i)
    sum += std::abs(int(back[i]) - int(k.rgb[i]));
  EXPECT_LT(sum / back.size(), 3.0);
  EXPECT_THROW(decode_rgb_image(jpg, k.width + 1, k.height, ImageCodec::kJpeg), InputError);
  EXPECT_THROW(decode_rgb_image(png, k.width, k.height, ImageCodec::kJpeg), InputError);
  EXPECT_THROW(
      decode_rgb_image({jpg.begin(), jpg.begin() + 40}, k.width, k.height, ImageCodec::kJpeg),
      InputError);
}

// Not a benchmark: prints bytes per Gaussian for random and for map-like (spatially
// coherent, sorted) Gaussians, so a regression in the codec is visible in the test log.
TEST(GaussianBlob, CompressionRatioIsPrinted) {
  for (int degree : {0, 3}) {
    const std::size_t n = 20000;
    const Gaussians random = random_gaussians(degree, n, 11);
    Gaussians coherent(degree);
    std::mt19937 rng(5);
    std::normal_distribution<float> noise(0.f, 0.01f);
    for (std::size_t i = 0; i < n; ++i) {
      const float x = static_cast<float>(i % 200) * 0.05f, y = static_cast<float>(i / 200) * 0.05f;
      std::vector<float> sh(coherent.sh_coeffs() * 3, 0.f);
      sh[0] = 0.3f + noise(rng);
      sh[1] = 0.2f + noise(rng);
      sh[2] = 0.1f + noise(rng);
      for (std::size_t j = 3; j < sh.size(); ++j)
        sh[j] = noise(rng) * 0.1f;
      coherent.push_back({x, y, noise(rng)}, {-3.5f + noise(rng), -3.5f + noise(rng), -6.f},
                         {1.f, noise(rng), noise(rng), noise(rng)}, 2.f + noise(rng), sh);
    }
    const double raw = static_cast<double>(floats_per_gaussian(degree) * 4);
    const double r = static_cast<double>(encode_gaussian_blob(random).size()) / n;
    const double c = static_cast<double>(encode_gaussian_blob(coherent).size()) / n;
    std::printf(
        "[ blob     ] SH degree %d: raw %.0f B/Gaussian, random %.1f B (%.2fx), "
        "map-like %.1f B (%.2fx)\n",
        degree, raw, r, raw / r, c, raw / c);
    EXPECT_LT(r, raw * 1.01 + 1);  // never much larger than raw
  }
}

}  // namespace
