// Renders camera images of a Scene by ray casting one ray per pixel through a pinhole
// camera with OpenCV plumb-bob distortion.
#pragma once

#include <opencv2/core.hpp>

#include "core/se3.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/ray_caster.hpp"

namespace rmgs::sim {

struct ShadingParams {
  Eigen::Vector3f sun_direction{0.4f, 0.3f, 0.866f};  // towards the sun, world frame
  float ambient = 0.35f;
  float exposure = 1.0f;  // multiplies radiance before the sRGB-like tone curve
  float sky_brightness = 0.8f;
};

class CameraRenderer {
 public:
  CameraRenderer(const RayCaster& caster, const sensors::CameraIntrinsics& intrinsics);

  // RGB8 image (CV_8UC3, R first) as seen by the distorted camera at T_world_camera
  // (OpenCV camera frame: x right, y down, z forward).
  cv::Mat render(const core::SE3& T_world_camera, const ShadingParams& shading) const;

  // Pixel coordinates of a camera-frame point under the distortion model; false if behind.
  bool project(const Eigen::Vector3d& p_camera, Eigen::Vector2d& pixel) const;

 private:
  const RayCaster& caster_;
  sensors::CameraIntrinsics K_;
  std::vector<Eigen::Vector3f> pixel_rays_;  // undistorted unit rays per pixel, camera frame
};

}  // namespace rmgs::sim
