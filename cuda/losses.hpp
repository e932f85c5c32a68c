// The masked training losses on the GPU, with the semantics of render/losses.hpp (the CPU
// reference): L1 and depth L1 under a pixel mask, SSIM (11-tap Gaussian window σ = 1.5,
// zero padding, C1 = 0.01², C2 = 0.03², pixels outside the mask taken as 0 like the
// padding), gradients ACCUMULATED into caller buffers, and the geometric-support mask with
// its disk erosion. All image pointers are device pointers, layouts as render/images.hpp.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cuda/device_buffer.hpp"
#include "render/losses.hpp"

namespace rmgs::cuda {

// Scratch kept between calls (SSIM planes, reduction cells).
struct LossScratch {
  DeviceBuffer<float> planes;
  DeviceBuffer<double> sums;
  DeviceBuffer<unsigned long long> counts;
};

// out[p] = alpha[p] > threshold && (view_mask == null || view_mask[p]), as 0/1 bytes. The
// comparison is in double, as the CPU backend compares a float with a double setting.
void support_mask(const float* alpha, const std::uint8_t* view_mask, double threshold, int width,
                  int height, std::uint8_t* out);

// render::erode_mask(..., Structuring::kDisk) on device bytes: out(p) = 1 iff every pixel
// within Euclidean distance `radius` of p is inside the image and non-zero in `in`.
// radius <= 0 copies (binarized). `in` and `out` must not alias.
void erode_disk(const std::uint8_t* in, int width, int height, int radius, std::uint8_t* out);

// render::combined_loss for one view: pred/target RGB (3 channels), optional depth (both
// null: no depth term), mask (null: every pixel). grad_rgb / grad_depth (nullable) receive
// grad_weight * dtotal/dpred (+=). Synchronizes once (the loss values come back to the
// host). `masked_pixels`, when given, receives the number of mask pixels.
render::LossTerms combined_loss(const float* pred_rgb, const float* target_rgb,
                                const float* pred_depth, const float* target_depth,
                                const std::uint8_t* mask, int width, int height,
                                const render::LossWeights& weights, float grad_weight,
                                float* grad_rgb, float* grad_depth, LossScratch& scratch,
                                std::size_t* masked_pixels = nullptr);

}  // namespace rmgs::cuda
