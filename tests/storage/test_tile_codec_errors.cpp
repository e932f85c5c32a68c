// Malformed tile frames are rejected with an error naming the problem; bad encoder input
// is refused naming the Gaussian.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <functional>

#include "core/error.hpp"
#include "storage/tile_codec.hpp"
#include "tile_test_util.hpp"

namespace {

using namespace rmgs::storage;
using namespace rmgs_tile_test;
using ::testing::HasSubstr;
using Bytes = std::vector<std::uint8_t>;

Bytes good_frame() {
  return encode_tile({1, 2, 3}, 5, 8.0f, random_tile({1, 2, 3}, 8.0f, 40, 1, 2), {true});
}

template <class T>
void poke(Bytes& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}

void expect_rejected(const Bytes& b, const std::string& what) {
  try {
    decode_tile(b.data(), b.size());
    ADD_FAILURE() << "accepted a frame that should fail with '" << what << "'";
  } catch (const rmgs::core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

TEST(TileCodecErrors, TheGoodFrameDecodes) {
  const Bytes b = good_frame();
  EXPECT_EQ(decode_tile(b.data(), b.size()).header.count, 40u);
}

TEST(TileCodecErrors, ShortHeader) {
  Bytes b = good_frame();
  b.resize(39);
  expect_rejected(b, "shorter than its 40-byte header");
  expect_rejected(Bytes{}, "0 bytes");
}

TEST(TileCodecErrors, WrongOpcodeFlagsOrReserved) {
  Bytes b = good_frame();
  b[0] = 0x02;
  expect_rejected(b, "opcode 2");
  b = good_frame();
  b[1] = 0x03;
  expect_rejected(b, "unknown flag bits");
  b = good_frame();
  b[3] = 1;
  expect_rejected(b, "reserved");
}

TEST(TileCodecErrors, PayloadSizeMismatch) {
  Bytes b = good_frame();
  poke<std::uint32_t>(b, 20, 41);  // count one too many
  expect_rejected(b, "expected 1066");
  b = good_frame();
  b[1] = 0;  // SH 1 flag cleared: the payload is 9 bytes per Gaussian too long
  expect_rejected(b, "expected 680");
  b = good_frame();
  b.resize(b.size() - 3);  // truncated zstd frame
  expect_rejected(b, "payload");
  b = good_frame();
  b.push_back(0);  // a stray byte after the frame
  expect_rejected(b, "stray bytes");
  b = good_frame();
  b[kTileHeaderBytes] ^= 0xFF;  // not a zstd frame any more
  expect_rejected(b, "not a zstd frame");
  b = good_frame();
  b.resize(kTileHeaderBytes);  // header alone, no payload
  expect_rejected(b, "payload");
}

TEST(TileCodecErrors, BadHeaderValues) {
  Bytes b = good_frame();
  poke<float>(b, 28, 1.0f);
  poke<float>(b, 32, 0.5f);
  expect_rejected(b, "lmax 0.5");
  b = good_frame();
  poke<float>(b, 28, NAN);
  expect_rejected(b, "non-finite log-scale range");
  b = good_frame();
  poke<float>(b, 32, INFINITY);
  expect_rejected(b, "non-finite log-scale range");
  b = good_frame();
  poke<float>(b, 24, NAN);
  expect_rejected(b, "tile size");
  b = good_frame();
  poke<float>(b, 24, 0.0f);
  expect_rejected(b, "tile size");
  b = good_frame();
  poke<float>(b, 36, NAN);
  expect_rejected(b, "SH-1 scale");
  b = good_frame();
  poke<float>(b, 36, -1.0f);
  expect_rejected(b, "SH-1 scale");
  b = good_frame();
  poke<std::uint32_t>(b, 20, 0xFFFFFFFFu);
  expect_rejected(b, "above the limit");
}

void expect_encode_refused(const std::function<void(Gaussians&)>& damage, const std::string& what) {
  Gaussians g = random_tile({0, 0, 0}, 8.0f, 5, 1, 9);
  damage(g);
  try {
    encode_tile({0, 0, 0}, 1, 8.0f, g, {true});
    ADD_FAILURE() << "encoded Gaussians that should fail with '" << what << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

TEST(TileCodecErrors, EncoderRefusesBadGaussians) {
  expect_encode_refused([](Gaussians& g) { g.means[2].x() = NAN; }, "Gaussian 2: non-finite mean");
  expect_encode_refused([](Gaussians& g) { g.log_scales[1].z() = INFINITY; },
                        "Gaussian 1: non-finite log-scale");
  expect_encode_refused([](Gaussians& g) { g.rotations[0] = Eigen::Vector4f::Zero(); },
                        "Gaussian 0: zero-norm quaternion");
  expect_encode_refused([](Gaussians& g) { g.opacity_logits[4] = NAN; },
                        "Gaussian 4: non-finite opacity");
  expect_encode_refused([](Gaussians& g) { g.sh_of(3)[7] = NAN; },
                        "Gaussian 3: non-finite SH coefficient 7");
  expect_encode_refused([](Gaussians& g) { g.means[1].y() = 8.5f; },
                        "Gaussian 1: mean axis 1 lies outside the tile");
  expect_encode_refused([](Gaussians& g) { g.opacity_logits.pop_back(); }, "");
  EXPECT_THROW(encode_tile({0, 0, 0}, 1, 0.0f, Gaussians(0)), std::invalid_argument);
}

}  // namespace
