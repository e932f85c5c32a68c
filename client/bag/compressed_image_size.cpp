#include "bag/compressed_image_size.hpp"

#include <cstring>

namespace rmgs::bag {
namespace {

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         p[3];
}
std::uint32_t be16(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 8) | p[1];
}

}  // namespace

bool png_size(const std::uint8_t* d, std::size_t n, std::uint32_t& w, std::uint32_t& h) {
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  // Signature, then the IHDR chunk: length (4), "IHDR", width (4), height (4).
  if (n < 24 || std::memcmp(d, kSignature, 8) != 0 || std::memcmp(d + 12, "IHDR", 4) != 0)
    return false;
  w = be32(d + 16);
  h = be32(d + 20);
  return w > 0 && h > 0;
}

bool jpeg_size(const std::uint8_t* d, std::size_t n, std::uint32_t& w, std::uint32_t& h) {
  if (n < 4 || d[0] != 0xFF || d[1] != 0xD8) return false;
  std::size_t i = 2;
  // Walk the marker segments up to the first start-of-frame, which holds the size.
  while (i + 4 <= n) {
    if (d[i] != 0xFF) return false;
    const std::uint8_t marker = d[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      i += 2;  // markers without a length
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return false;  // end or scan before any frame
    const std::size_t len = be16(d + i + 2);
    if (len < 2 || i + 2 + len > n) return false;
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (len < 7) return false;
      h = be16(d + i + 5);
      w = be16(d + i + 7);
      return w > 0 && h > 0;
    }
    i += 2 + len;
  }
  return false;
}

}  // namespace rmgs::bag
