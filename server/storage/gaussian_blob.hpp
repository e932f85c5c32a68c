// map::Gaussians <-> a versioned, zstd-compressed binary blob (the segments table of the map
// store, DESIGN.md §6).
//
// Format version 1, little-endian:
//   offset  size  field
//   0       4     magic "RGSB"
//   4       2     format version (1)
//   6       1     SH degree (0..3)
//   7       1     flags: bit 0 = payload byte-shuffled (always set by this writer)
//   8       8     Gaussian count n
//   16      8     compressed payload size in bytes (= blob size - 24)
//   24      ...   one zstd frame (content size and checksum recorded) of the payload:
//                 float32 arrays, one after the other, as map::Gaussians holds them:
//                 means (3n, metres), log_scales (3n), rotations (4n, w x y z),
//                 opacity_logits (n), sh (n * K * 3, coefficient-major, RGB innermost;
//                 K = (degree + 1)²), byte-shuffled over the whole payload.
// Values are stored bit-exactly. A later format bumps the version; decode() keeps reading
// every version it ever wrote.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "map/gaussians.hpp"
#include "storage/zstd_codec.hpp"

namespace rmgs::storage {

constexpr std::uint16_t kGaussianBlobVersion = 1;
constexpr std::size_t kGaussianBlobHeaderBytes = 24;

// Throws std::invalid_argument when `g` is inconsistent (Gaussians::check_consistent), its SH
// degree is outside 0..3, or a value is non-finite (naming the Gaussian and the field).
std::vector<std::uint8_t> encode_gaussian_blob(const map::Gaussians& g,
                                               int zstd_level = kDefaultZstdLevel);

// Throws core::InputError saying what is wrong (short blob, bad magic, unknown format
// version or flags, SH degree, size mismatch, damaged or truncated zstd data, checksum,
// non-finite value); the caller prefixes where the blob came from.
map::Gaussians decode_gaussian_blob(const std::uint8_t* data, std::size_t bytes);
inline map::Gaussians decode_gaussian_blob(const std::vector<std::uint8_t>& blob) {
  return decode_gaussian_blob(blob.data(), blob.size());
}

// Header fields without decompressing (same header checks as decode).
struct GaussianBlobInfo {
  std::uint16_t version = 0;
  int sh_degree = 0;
  std::uint64_t count = 0;
  std::uint64_t compressed_bytes = 0;
};
GaussianBlobInfo inspect_gaussian_blob(const std::uint8_t* data, std::size_t bytes);

// float32 values per Gaussian at an SH degree: 3 + 3 + 4 + 1 + 3 (degree + 1)².
constexpr std::size_t floats_per_gaussian(int degree) {
  return 11 + 3 * static_cast<std::size_t>(map::sh_coeffs_for_degree(degree));
}

}  // namespace rmgs::storage
