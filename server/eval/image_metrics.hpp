// Image-quality metrics between a rendered and a reference RGB view (issue 5, evaluation):
// PSNR and SSIM, as the 3DGS evaluation computes them.
//
// Conventions shared by both functions:
// - Images are RgbImage: float RGB interleaved, row-major, nominally in [0, 1] (peak 1.0).
//   Both images are clamped to [0, 1] first (3DGS clamps its renders the same way), so a
//   render that overshoots is not rewarded or penalized beyond the displayable range.
//   RGB8 images (keyframes) convert with rgb8_to_image (value / 255).
// - The optional mask (width * height bytes, non-zero = counts; empty = every pixel)
//   selects the pixels that count.
// - Throws std::invalid_argument when sizes disagree, an image is empty, a value is not
//   finite, or the mask selects no pixel.
#pragma once

#include <cstdint>
#include <vector>

namespace rmgs::eval {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<float> rgb;  // 3 per pixel, [0, 1]

  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
};

// value / 255 per channel; `rgb8` holds width * height * 3 bytes (else std::invalid_argument).
RgbImage rgb8_to_image(const std::vector<std::uint8_t>& rgb8, int width, int height);

// PSNR cap: identical images (MSE = 0) give exactly this instead of +infinity, so per-view
// tables, means and JSON (which has no infinity) stay finite. 100 dB is MSE 1e-10, far
// beyond any real render (8-bit quantization alone is ~59 dB).
constexpr double kPsnrCapDb = 100.0;

// 10 · log10(1 / MSE), MSE over the masked pixels × 3 channels (peak 1.0), at most
// kPsnrCapDb.
double psnr(const RgbImage& rendered, const RgbImage& reference,
            const std::vector<std::uint8_t>& mask = {});

// Mean SSIM over masked pixels × channels, computed by render::ssim (render/losses.hpp) in
// double precision: the 3DGS reference (11-tap Gaussian window, σ = 1.5, C1 = 0.01²,
// C2 = 0.03², zero padding at the border), so values match the training loss and the
// published 3DGS numbers. Pixels outside the mask are treated like the border padding. 1
// for identical images.
double ssim(const RgbImage& rendered, const RgbImage& reference,
            const std::vector<std::uint8_t>& mask = {});

}  // namespace rmgs::eval
