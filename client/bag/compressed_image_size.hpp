// Image size from the header of a JPEG or PNG stream, without decoding the pixels: the
// reader fills CameraImage::width/height for sensor_msgs/CompressedImage, which does not
// carry them.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rmgs::bag {

// false when the bytes are not a well-formed header of that format.
bool png_size(const std::uint8_t* data, std::size_t size, std::uint32_t& width,
              std::uint32_t& height);
bool jpeg_size(const std::uint8_t* data, std::size_t size, std::uint32_t& width,
               std::uint32_t& height);

}  // namespace rmgs::bag
