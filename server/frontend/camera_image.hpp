// Camera images as the front-end uses them: decoded to RGB8 and undistorted to the pinhole
// model of the rig's intrinsics (the distortion coefficients k1 k2 p1 p2 k3 removed), plus
// the LiDAR depth image and point colours that come from projecting points into it.
// Camera frame C is OpenCV's (x right, y down, z forward); depth is camera z in metres.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/se3.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

class ImageUndistorter {
 public:
  explicit ImageUndistorter(const sensors::CameraIntrinsics& K);
  // Decodes (jpeg/png/rgb8/bgr8/mono8) and undistorts. Throws core::InputError when the image
  // cannot be decoded or its size differs from the intrinsics'.
  cv::Mat rgb(const sensors::CameraImage& image) const;  // CV_8UC3, RGB order
  bool identity() const { return map_x_.empty(); }

 private:
  sensors::CameraIntrinsics K_;
  cv::Mat map_x_, map_y_;  // empty when there is no distortion
};

// Pinhole projection of a point in C; false behind the camera (z < near) or outside.
bool project_pinhole(const sensors::CameraIntrinsics& K, const core::Vec3& p_cam, double near_m,
                     double* u, double* v);

// The nearest depth (camera z, m) per pixel of the given world points, 0 where none; a point
// covers its pixel only (LiDAR depth is sparse).
std::vector<float> depth_image(const sensors::CameraIntrinsics& K, const core::SE3& T_camera_world,
                               const std::vector<core::Vec3>& points_world);

// The RGB of each world point's pixel (bilinear) when it projects into the image and is not
// occluded in `depth` by more than occlusion_m; `colored[i]` says which got one.
void color_points(const cv::Mat& rgb, const sensors::CameraIntrinsics& K,
                  const core::SE3& T_camera_world, const std::vector<core::Vec3>& points_world,
                  const std::vector<float>& depth, double occlusion_m,
                  std::vector<std::array<std::uint8_t, 3>>* colors,
                  std::vector<std::uint8_t>* colored);

}  // namespace rmgs::frontend
