// The viewer's tile frame (web/PROTOCOL.md, "0x01 tile"): the Gaussians of one cube of the
// world, quantized and zstd-compressed, with a 40-byte little-endian header.
//
// Quantization (per tile; bounds measured by tests/storage/test_tile_codec.cpp):
//   position   3 × u16 in the tile: error ≤ s / 131070 per axis (0.061 mm in 8 m tiles)
//   log scale  3 × u8 over [lmin, lmax] of the tile: error ≤ (lmax − lmin) / 510
//   rotation   u32 "smallest three" (2 + 3 × 10 bits): angle error ≤ 0.005 rad
//   colour     RGBA8 of clamp(SH-0 colour) and sigmoid(opacity): error ≤ 0.5 / 255
//   SH 1       9 × i8 scaled by the tile's largest |coefficient| c1: error ≤ c1 / 254
// The tile of a mean m is floor(m / s) per axis; the tile covers [k·s, (k+1)·s).
//
// The encoder serves the viewer's publisher; the decoder serves tests and the PSNR figure
// (the browser has its own, web/src), and validates everything since frames are bytes from
// outside.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "map/gaussians.hpp"
#include "storage/zstd_codec.hpp"

namespace rmgs::storage {

constexpr std::uint8_t kTileOpcode = 0x01;
constexpr std::size_t kTileHeaderBytes = 40;
constexpr std::uint8_t kTileFlagSh1 = 0x01;
// Uncompressed bytes per Gaussian: position 6 + log scale 3 + rotation 4 + RGBA 4, SH 1 9.
constexpr std::size_t kTileBytesPerGaussian = 17;
constexpr std::size_t kTileSh1BytesPerGaussian = 9;
// Largest count a decoder accepts (a 2^24-Gaussian tile is ~440 MB unpacked): guards the
// allocation against a forged header.
constexpr std::uint32_t kTileMaxCount = 1u << 24;

struct TileKey {
  std::int32_t x = 0, y = 0, z = 0;
  bool operator==(const TileKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const TileKey& o) const { return !(*this == o); }
  bool operator<(const TileKey& o) const {
    return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z);
  }
};

struct TileKeyHash {
  std::size_t operator()(const TileKey& k) const {
    std::uint64_t h = std::uint32_t(k.x);
    h = h * 0x9E3779B97F4A7C15ull ^ std::uint32_t(k.y);
    h = h * 0x9E3779B97F4A7C15ull ^ std::uint32_t(k.z);
    return std::size_t(h ^ (h >> 29));
  }
};

// The tile containing `mean` (metres, world frame) for tiles of `tile_size_m`. Throws
// std::invalid_argument when the size is not a positive finite number, the mean is not
// finite, or the key falls outside int32.
TileKey tile_key_of(const Eigen::Vector3f& mean, float tile_size_m);

// The fields of the 40-byte header (PROTOCOL.md's table).
struct TileHeader {
  TileKey key;
  std::uint32_t version = 0;
  std::uint32_t count = 0;
  float tile_size_m = 0;
  float log_scale_min = 0, log_scale_max = 0;  // lmin, lmax
  float sh1_scale = 0;                         // c1; 0 without SH 1
  bool has_sh1 = false;
};

// A tile quantized but not yet compressed: the header (version still to be set) and the
// structure-of-arrays payload. The publisher hashes `payload` to see whether a tile changed.
struct QuantizedTile {
  TileHeader header;
  std::vector<std::uint8_t> payload;  // count · (17 + 9·has_sh1) bytes
  // order[o]: which input Gaussian (position in `indices`, or in `g`) is Gaussian o of the
  // payload; the identity unless TileEncodeOptions::spatial_order.
  std::vector<std::uint32_t> order;
};

struct TileEncodeOptions {
  // SH degree 1 is written when asked for AND the Gaussians have degree ≥ 1; degree 0 sets
  // carry no SH 1 (the flag stays clear).
  bool sh1 = false;
  int zstd_level = kDefaultZstdLevel;
  // Writes the Gaussians in z order of their quantized positions instead of input order:
  // the tile's content is the same set, and zstd compresses it better.
  bool spatial_order = false;
};

// Quantizes the Gaussians `indices` of `g` (all of `g` when `indices` is null) into the tile
// `key` of size `tile_size_m`. Each mean must lie in the tile (within 1e-4 of its size,
// for rounding at the faces; those are clamped in). Throws std::invalid_argument naming the
// Gaussian and what is wrong: inconsistent arrays, an index out of range, a non-finite
// value, a zero-norm quaternion, a mean outside the tile, a count above kTileMaxCount.
QuantizedTile quantize_tile(const TileKey& key, float tile_size_m, const map::Gaussians& g,
                            const std::vector<std::uint32_t>* indices,
                            const TileEncodeOptions& options = {});

// The wire frame: header with `version`, then one zstd frame of the payload.
std::vector<std::uint8_t> tile_frame(const QuantizedTile& tile, std::uint32_t version,
                                     int zstd_level = kDefaultZstdLevel);

// quantize_tile + tile_frame.
std::vector<std::uint8_t> encode_tile(const TileKey& key, std::uint32_t version, float tile_size_m,
                                      const map::Gaussians& g,
                                      const TileEncodeOptions& options = {});

// The frame that removes a tile from the client (count 0, empty zstd payload).
std::vector<std::uint8_t> empty_tile_frame(const TileKey& key, std::uint32_t version,
                                           float tile_size_m);

// A decoded tile, exactly as PROTOCOL.md's decoding formulas give it.
struct DecodedTile {
  TileHeader header;
  std::vector<Eigen::Vector3f> means;       // metres, world frame
  std::vector<Eigen::Vector3f> log_scales;  // scale = exp
  std::vector<Eigen::Vector4f> rotations;   // w, x, y, z; unit up to quantization
  std::vector<std::array<std::uint8_t, 4>> rgba;
  std::vector<float> sh1;  // count · 9 when has_sh1 (k = 1..3, RGB innermost), else empty
};

// Parses and checks the header alone. Throws core::InputError saying what is wrong: fewer
// than 40 bytes, wrong opcode, unknown flag bits, non-zero reserved bytes, a tile size that
// is not positive and finite, non-finite lmin/lmax/c1, lmax < lmin, c1 < 0, count above
// kTileMaxCount.
TileHeader parse_tile_header(const std::uint8_t* data, std::size_t bytes);

// Parses, checks and decodes a whole frame. Throws core::InputError for a bad header (as
// above) or a payload that is not one zstd frame of exactly the size the count implies.
DecodedTile decode_tile(const std::uint8_t* data, std::size_t bytes);

// The decoded tile as Gaussians: SH degree 1 with SH 1, else 0; DC from the RGB bytes,
// opacity logit from A (clamped to (0, 1) so it stays finite).
map::Gaussians to_gaussians(const DecodedTile& tile);

}  // namespace rmgs::storage
