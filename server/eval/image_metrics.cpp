#include "eval/image_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "render/losses.hpp"

namespace rmgs::eval {

namespace {

void check_pair(const char* what, const RgbImage& a, const RgbImage& b,
                const std::vector<std::uint8_t>& mask) {
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument(std::string(what) + ": " + why);
  };
  if (a.width <= 0 || a.height <= 0) fail("empty image");
  if (a.width != b.width || a.height != b.height)
    fail("rendered " + std::to_string(a.width) + "x" + std::to_string(a.height) + " vs reference " +
         std::to_string(b.width) + "x" + std::to_string(b.height));
  for (const RgbImage* im : {&a, &b}) {
    if (im->rgb.size() != 3 * im->pixels())
      fail("image holds " + std::to_string(im->rgb.size()) + " values, expected 3 x " +
           std::to_string(im->pixels()));
    for (const float v : im->rgb)
      if (!std::isfinite(v)) fail("non-finite pixel value");
  }
  if (!mask.empty()) {
    if (mask.size() != a.pixels())
      fail("mask of " + std::to_string(mask.size()) + " pixels for " + std::to_string(a.pixels()));
    if (std::none_of(mask.begin(), mask.end(), [](std::uint8_t m) { return m != 0; }))
      fail("the mask selects no pixel");
  }
}

double clamp01(float v) {
  return std::clamp(double(v), 0.0, 1.0);
}

}  // namespace

RgbImage rgb8_to_image(const std::vector<std::uint8_t>& rgb8, int width, int height) {
  if (width <= 0 || height <= 0 || rgb8.size() != 3 * std::size_t(width) * std::size_t(height))
    throw std::invalid_argument("rgb8_to_image: " + std::to_string(rgb8.size()) + " bytes for " +
                                std::to_string(width) + "x" + std::to_string(height));
  RgbImage im;
  im.width = width;
  im.height = height;
  im.rgb.resize(rgb8.size());
  for (std::size_t i = 0; i < rgb8.size(); ++i)
    im.rgb[i] = float(rgb8[i]) / 255.f;
  return im;
}

double psnr(const RgbImage& rendered, const RgbImage& reference,
            const std::vector<std::uint8_t>& mask) {
  check_pair("psnr", rendered, reference, mask);
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t p = 0; p < rendered.pixels(); ++p) {
    if (!mask.empty() && mask[p] == 0) continue;
    for (std::size_t c = 0; c < 3; ++c) {
      const double d = clamp01(rendered.rgb[3 * p + c]) - clamp01(reference.rgb[3 * p + c]);
      sum += d * d;
    }
    n += 3;
  }
  const double mse = sum / double(n);
  // The cap is reached at MSE = 10^(-cap/10); below that (including 0) the cap is returned.
  if (mse <= std::pow(10.0, -kPsnrCapDb / 10.0)) return kPsnrCapDb;
  return 10.0 * std::log10(1.0 / mse);
}

double ssim(const RgbImage& rendered, const RgbImage& reference,
            const std::vector<std::uint8_t>& mask) {
  check_pair("ssim", rendered, reference, mask);
  // Double precision: the float path accumulates the mean in float, and an evaluation
  // number should not depend on that.
  std::vector<double> a(rendered.rgb.size()), b(reference.rgb.size());
  std::transform(rendered.rgb.begin(), rendered.rgb.end(), a.begin(), clamp01);
  std::transform(reference.rgb.begin(), reference.rgb.end(), b.begin(), clamp01);
  const render::ImageViewT<double> va(a, rendered.width, rendered.height, 3);
  const render::ImageViewT<double> vb(b, reference.width, reference.height, 3);
  const render::MaskView m(mask, rendered.width, rendered.height);
  return render::ssim<double>(va, vb, m);
}

}  // namespace rmgs::eval
