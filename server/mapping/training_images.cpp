#include "mapping/training_images.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace rmgs::mapping {

namespace {

void check_sizes(std::size_t have, int w, int h, int w2, int h2, int channels, const char* what) {
  if (w <= 0 || h <= 0 || w2 <= 0 || h2 <= 0)
    throw std::invalid_argument(std::string(what) + ": image sizes must be positive");
  if (have != std::size_t(w) * std::size_t(h) * std::size_t(channels))
    throw std::invalid_argument(std::string(what) + ": buffer has " + std::to_string(have) +
                                " values, expected " + std::to_string(w) + " x " +
                                std::to_string(h) + " x " + std::to_string(channels));
}

}  // namespace

std::vector<std::uint8_t> resize_rgb8(const std::vector<std::uint8_t>& rgb, int w, int h, int w2,
                                      int h2) {
  check_sizes(rgb.size(), w, h, w2, h2, 3, "resize_rgb8");
  if (w == w2 && h == h2) return rgb;
  const cv::Mat src(h, w, CV_8UC3, const_cast<std::uint8_t*>(rgb.data()));
  std::vector<std::uint8_t> out(std::size_t(w2) * h2 * 3);
  cv::Mat dst(h2, w2, CV_8UC3, out.data());
  // INTER_AREA when shrinking (no aliasing); linear when growing.
  cv::resize(src, dst, dst.size(), 0, 0, w2 < w ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

std::vector<float> resize_depth_nearest(const std::vector<float>& depth, int w, int h, int w2,
                                        int h2) {
  check_sizes(depth.size(), w, h, w2, h2, 1, "resize_depth_nearest");
  if (w == w2 && h == h2) return depth;
  std::vector<float> out(std::size_t(w2) * h2, 0.f);
  for (int y2 = 0; y2 < h2; ++y2) {
    const int y0 = y2 * h / h2, y1 = std::max(y0 + 1, (y2 + 1) * h / h2);
    for (int x2 = 0; x2 < w2; ++x2) {
      const int x0 = x2 * w / w2, x1 = std::max(x0 + 1, (x2 + 1) * w / w2);
      float best = 0.f;
      for (int y = y0; y < std::min(y1, h); ++y)
        for (int x = x0; x < std::min(x1, w); ++x) {
          const float d = depth[std::size_t(y) * w + x];
          if (d > 0.f && (best == 0.f || d < best)) best = d;
        }
      out[std::size_t(y2) * w2 + x2] = best;
    }
  }
  return out;
}

}  // namespace rmgs::mapping
