// Renders camera images of a Scene by ray casting one ray per pixel (or s x s stratified
// sub-pixel rays) through a pinhole camera with OpenCV plumb-bob distortion.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/se3.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/ray_caster.hpp"

namespace rmgs::sim {

struct ShadingParams {
  Eigen::Vector3f sun_direction{0.4f, 0.3f, 0.866f};  // towards the sun, world frame
  float ambient = 0.35f;
  float exposure = 1.0f;  // multiplies radiance before the sRGB-like tone curve
  float sky_brightness = 0.8f;
  float sun_intensity = 0.9f;  // direct light on a surface facing the sun (linear)
  bool shadows = true;         // a shadow ray per sunlit sample (about +10-25% time)
};

class CameraRenderer {
 public:
  // supersample s in [1, 4]: s x s stratified rays per pixel, averaged in linear radiance.
  // s = 1 is the default: textures are already footprint-filtered, only geometric edges
  // alias; s = 2 costs ~4x (about 45 -> 170 ms per 640 x 512 frame on one core).
  // Throws std::invalid_argument on bad intrinsics or supersample.
  CameraRenderer(const RayCaster& caster, const sensors::CameraIntrinsics& intrinsics,
                 int supersample = 1);

  // RGB8 image (CV_8UC3, R first) as seen by the distorted camera at T_world_camera
  // (OpenCV camera frame: x right, y down, z forward), every ray cast at trajectory time
  // time_s (where the caster's movers are). When depth is not null, also writes the z-depth
  // (metres along the camera z axis, 0 = no hit) of each pixel centre ray to *depth
  // (CV_32FC1).
  cv::Mat render(const core::SE3& T_world_camera, const ShadingParams& shading,
                 cv::Mat* depth = nullptr, double time_s = 0.0) const;
  // Linear radiance (CV_32FC3, R first; exposure applied, not clipped) with row r seen from
  // T_world_camera_rows[r]: a rolling shutter's rows, each from the pose at its own time.
  // One pose: every row from it. tone_map(render_linear({T}, shading)) == render(T, shading),
  // byte for byte. row_times_s: the trajectory time of each row's rays (where the caster's
  // movers are), as many as poses; empty: time 0. Throws std::invalid_argument unless 1 or
  // height poses are given, or on a row_times_s of another size.
  cv::Mat render_linear(const std::vector<core::SE3>& T_world_camera_rows,
                        const ShadingParams& shading,
                        const std::vector<double>& row_times_s = {}) const;
  // The renderer's tone curve: clip linear radiance (CV_32FC3) to [0, 1], sRGB-encode to 8 bit.
  static cv::Mat tone_map(const cv::Mat& linear);

  // Pixel coordinates of a camera-frame point under the distortion model; false if behind.
  // Pixel centres are at integer coordinates (cv::projectPoints convention).
  bool project(const Eigen::Vector3d& p_camera, Eigen::Vector2d& pixel) const;
  // Unit camera-frame ray through a (distorted) pixel position; false where the distortion
  // cannot be inverted (outside the model's monotonic region).
  bool unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d& ray) const;
  // Precomputed unit ray of pixel centre (col, row); zero where unproject failed.
  const Eigen::Vector3f& pixel_ray(int col, int row) const {
    return pixel_rays_[static_cast<std::size_t>(row) * K_.width + col];
  }

  const sensors::CameraIntrinsics& intrinsics() const { return K_; }
  int supersample() const { return supersample_; }

 private:
  struct RowPose {
    Eigen::Matrix3f R;  // camera to world
    Eigen::Vector3f origin;
    double time_s = 0;  // trajectory time of the row's rays
  };
  static RowPose row_pose(const core::SE3& T_world_camera, double time_s = 0);
  // Traces every pixel; writes the 8-bit image, the linear radiance and the depth where the
  // pointer is not null. rows: one pose, or one per image row.
  void trace(const std::vector<RowPose>& rows, const ShadingParams& shading, cv::Mat* image,
             cv::Mat* linear, cv::Mat* depth) const;

  const RayCaster& caster_;
  sensors::CameraIntrinsics K_;
  int supersample_ = 1;
  std::vector<Eigen::Vector3f> pixel_rays_;  // undistorted unit rays per pixel, camera frame
  std::vector<Eigen::Vector3f> sub_rays_;    // s*s rays per pixel when supersample > 1
};

}  // namespace rmgs::sim
