// Light, non-owning views of images and pixel masks for the training losses, and binary
// mask erosion.
//
// Layout (as render/images.hpp): row-major, pixel (u, v) at index v * width + u, channels
// interleaved, so element (u, v, c) is data[(v * width + u) * channels + c].
// Views never own memory: the caller keeps the buffer alive while the view is used.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rmgs::render {

template <class T>
struct ImageViewT {
  const T* data = nullptr;  // null: no image (e.g. a loss term without depth)
  int width = 0, height = 0, channels = 0;

  ImageViewT() = default;
  ImageViewT(const T* d, int w, int h, int c) : data(d), width(w), height(h), channels(c) {}
  // Views a vector; throws std::invalid_argument when its size is not w * h * c.
  ImageViewT(const std::vector<T>& v, int w, int h, int c) : ImageViewT(v.data(), w, h, c) {
    if (v.size() != size())
      throw std::invalid_argument("ImageView: vector of " + std::to_string(v.size()) +
                                  " values for " + std::to_string(w) + "x" + std::to_string(h) +
                                  "x" + std::to_string(c));
  }

  bool empty() const { return data == nullptr; }
  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
  std::size_t size() const { return pixels() * std::size_t(channels); }
  T at(int u, int v, int c = 0) const { return data[(std::size_t(v) * width + u) * channels + c]; }
};

using ImageView = ImageViewT<float>;

// One byte per pixel, non-zero = inside. An empty view (null data) means "every pixel".
struct MaskView {
  const std::uint8_t* data = nullptr;
  int width = 0, height = 0;

  MaskView() = default;
  MaskView(const std::uint8_t* d, int w, int h) : data(d), width(w), height(h) {}
  // An empty vector gives the all-pixels mask; otherwise its size must be w * h.
  MaskView(const std::vector<std::uint8_t>& m, int w, int h)
      : data(m.empty() ? nullptr : m.data()), width(w), height(h) {
    if (!m.empty() && m.size() != std::size_t(w) * std::size_t(h))
      throw std::invalid_argument("MaskView: mask of " + std::to_string(m.size()) + " pixels for " +
                                  std::to_string(w) + "x" + std::to_string(h));
  }

  bool empty() const { return data == nullptr; }
  bool inside(std::size_t pixel) const { return data == nullptr || data[pixel] != 0; }
};

// Structuring element of the erosion, both centred on the pixel, radius r in pixels:
//   kSquare: the (2r+1) x (2r+1) square (Chebyshev distance <= r); separable, O(pixels).
//   kDisk:   the pixels with dx² + dy² <= r² (Euclidean; isotropic); O(pixels * r).
enum class Structuring { kSquare, kDisk };

// Binary erosion: out(p) = 1 iff every pixel of the structuring element centred at p is
// inside `mask`. Pixels beyond the image border count as outside, so a full mask erodes by
// r from the borders. radius <= 0 copies the mask (binarized to 0/1). An empty mask means
// "all pixels" and is eroded as such. Returns w * h bytes, 0 or 1; multi-threaded over rows.
// Throws std::invalid_argument on a negative size.
std::vector<std::uint8_t> erode_mask(const MaskView& mask, int radius,
                                     Structuring shape = Structuring::kDisk);

}  // namespace rmgs::render
