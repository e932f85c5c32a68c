#include "render/camera.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rmgs::render {

void Camera::check() const {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("render::Camera: size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is not positive");
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(cx) || !std::isfinite(cy))
    throw std::invalid_argument("render::Camera: focal lengths must be positive and finite");
  if (!(near_m > 0) || !(far_m > near_m))
    throw std::invalid_argument("render::Camera: need 0 < near < far");
}

}  // namespace rmgs::render
