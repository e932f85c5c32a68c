// zstd compression of byte and float32 buffers, for the map store's blobs (DESIGN.md §6).
//
// Every frame carries its content size and a 32-bit content checksum, so a damaged blob is
// detected on decompression. Float arrays are byte-shuffled before compression (all first
// bytes, then all second bytes, ...: sign/exponent bytes of neighbouring values are alike,
// which zstd finds; mantissa noise stays apart). Little-endian hosts only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rmgs::storage {

// Default level: zstd's own default (fast; higher levels gain little on float noise).
constexpr int kDefaultZstdLevel = 3;

// One zstd frame of `bytes` bytes of `data`. Throws std::invalid_argument for a level
// outside zstd's range, std::runtime_error if zstd fails.
std::vector<std::uint8_t> zstd_compress(const void* data, std::size_t bytes,
                                        int level = kDefaultZstdLevel);

// Decompresses one frame that must hold exactly `expected_bytes` bytes. Throws
// core::InputError (no prefix: the caller names the blob) when the data are not one valid
// frame, the recorded size differs, or the checksum fails.
std::vector<std::uint8_t> zstd_decompress(const std::uint8_t* data, std::size_t bytes,
                                          std::size_t expected_bytes);

// Byte-shuffles `count` float32 values and compresses them.
std::vector<std::uint8_t> compress_floats(const float* values, std::size_t count,
                                          int level = kDefaultZstdLevel);
// The inverse: exactly `count` values (else core::InputError, as zstd_decompress).
std::vector<float> decompress_floats(const std::uint8_t* data, std::size_t bytes,
                                     std::size_t count);

// The shuffle itself, exposed for tests: out[b * count + i] = byte b of value i.
void shuffle_bytes(const std::uint8_t* in, std::size_t count, std::size_t width, std::uint8_t* out);
void unshuffle_bytes(const std::uint8_t* in, std::size_t count, std::size_t width,
                     std::uint8_t* out);

}  // namespace rmgs::storage
