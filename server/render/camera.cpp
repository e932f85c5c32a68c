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

core::SE3 look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  x = x.norm() < 1e-9 ? Eigen::Vector3d::UnitX() : x.normalized();
  const Eigen::Vector3d y = z.cross(x);
  core::Mat3 R_world_camera;
  R_world_camera << x, y, z;
  return core::SE3(core::SO3::from_matrix(R_world_camera), eye).inverse();
}

}  // namespace rmgs::render
