// Per-pixel Gaussian attribute maps predicted by the feed-forward model for one loopframe
// image, and their bilinear sampling (PAPER.md Sec. III-B: "bilinear interpolation of the
// maps"). Layout as render/images.hpp: row-major, pixel (u, v) at index v * width + u,
// channels interleaved; pixel (u, v) is sampled at exactly (u, v) like render::Camera.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

namespace rmgs::mapping {

// The attributes at one image position, activations applied.
struct FfmAttributes {
  Eigen::Vector3f scale_ratio;  // > 0, per Gaussian axis; the cascade keeps the ratios
  Eigen::Vector4f quat_wxyz;    // unit norm, camera frame (OpenCV axes)
  float opacity = 0.0f;         // as the model's activation gives it (sigmoid: (0, 1))
  Eigen::Vector3f sh_dc;
  std::vector<float> sh_rest;  // sh_rest_count values, PLY f_rest_* order; empty if none
};

struct FfmPrediction {
  int width = 0, height = 0;        // the input image's resolution
  int sh_rest_count = 0;            // higher SH values per pixel (0: the model predicts none)
  std::vector<float> scale_ratio;   // 3 per pixel
  std::vector<float> quat_wxyz;     // 4 per pixel, unit norm where valid
  std::vector<float> opacity;       // 1 per pixel
  std::vector<float> sh_dc;         // 3 per pixel
  std::vector<float> sh_rest;       // sh_rest_count per pixel
  std::vector<std::uint8_t> valid;  // 1 per pixel: 1 = the model's prediction is usable

  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }

  // Bilinear interpolation at (u, v) over the 2 x 2 pixels around it. Empty when (u, v) is
  // outside [0, width - 1] x [0, height - 1] or any of those pixels is invalid (a pixel
  // at an exact integer position still needs its neighbours: the rule does not depend on
  // rounding). Quaternions are sign-aligned to the first neighbour before blending (q and
  // -q are one rotation) and renormalized; the scale ratios are blended linearly.
  std::optional<FfmAttributes> sample(double u, double v) const;
};

}  // namespace rmgs::mapping
