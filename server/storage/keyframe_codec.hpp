// Keyframe images and depth as map-store blobs (DESIGN.md §6): RGB8 images as JPEG (lossy,
// small) or PNG (lossless) through OpenCV; depth as zstd-compressed float32 (exact).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "storage/zstd_codec.hpp"

namespace rmgs::storage {

enum class ImageCodec { kJpeg, kPng };

// "jpeg" / "png", the names stored in keyframes.image_format.
const char* image_codec_name(ImageCodec c);
// Throws core::InputError for any other name.
ImageCodec parse_image_codec(const std::string& name);

// Encodes width x height RGB8 pixels (row-major, 3 bytes each; rgb.size() must match, else
// std::invalid_argument). jpeg_quality in [1, 100] (ignored for PNG). Throws
// std::runtime_error if OpenCV cannot encode.
std::vector<std::uint8_t> encode_rgb_image(const std::vector<std::uint8_t>& rgb, int width,
                                           int height, ImageCodec codec, int jpeg_quality = 95);

// Decodes to RGB8 and checks the size is width x height; throws core::InputError when the
// data are not an image of that codec or size.
std::vector<std::uint8_t> decode_rgb_image(const std::vector<std::uint8_t>& data, int width,
                                           int height, ImageCodec codec);

// Depth: `pixels` float32 values (metres), exact round trip. decode throws core::InputError
// when the data are damaged, hold another number of values, or a value is negative or
// non-finite.
std::vector<std::uint8_t> encode_depth(const std::vector<float>& depth,
                                       int zstd_level = kDefaultZstdLevel);
std::vector<float> decode_depth(const std::vector<std::uint8_t>& data, std::size_t pixels);

}  // namespace rmgs::storage
