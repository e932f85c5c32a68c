// What the rasterizer produces and what its backward pass consumes and returns.
// Images are row-major, pixel (u, v) at index v * width + u; RGB interleaved.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "map/gaussians.hpp"

namespace rmgs::render {

template <class T>
struct RenderImagesT {
  int width = 0, height = 0;
  std::vector<T> rgb;    // 3 per pixel: Σ cᵢ Tᵢ αᵢ + T_final · background
  std::vector<T> depth;  // expected depth D = Σ zᵢ Tᵢ αᵢ (camera z, metres; no background)
  std::vector<T> alpha;  // accumulated opacity Σ Tᵢ αᵢ = 1 − T_final
  std::vector<std::uint32_t> contributors;  // Gaussians composited per pixel
  // Per Gaussian:
  std::vector<std::uint8_t> visible;  // touched at least one pixel
  std::vector<float> radius_px;       // screen radius of its extent (0 when culled)

  // D/α, the depth of the surface itself (0 where α = 0).
  T normalized_depth(std::size_t pixel) const {
    return alpha[pixel] > T(0) ? depth[pixel] / alpha[pixel] : T(0);
  }
};

// dL/d(image); an empty vector means the loss does not depend on that image.
template <class T>
struct ImageGradsT {
  std::vector<T> rgb, depth, alpha;
};

// dL/d(parameters) in the layout of the Gaussians (pre-activation parameters), plus the
// gradient with respect to each Gaussian's projected 2D mean (pixels), the densification
// signal.
template <class T>
struct GaussianGradsT {
  map::GaussiansT<T> params;
  std::vector<Eigen::Matrix<T, 2, 1>> means2d;
};

using RenderImages = RenderImagesT<float>;
using ImageGrads = ImageGradsT<float>;
using GaussianGrads = GaussianGradsT<float>;

}  // namespace rmgs::render
