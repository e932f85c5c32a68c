// The visual part of the front-end as the estimator uses it: one object per camera that owns
// the visual map, the current image pyramid and the photometric update. Per camera frame,
// after the LiDAR update at the same time:
//   VisualUpdateStats s = visual.update(image, belief);      // refine the belief
//   visual.add_frame(image, belief.x, world_points);          // grow / refresh the map
// `image` is the undistorted frame at the camera's intrinsics (K only; the size must match):
// grayscale CV_8UC1 or CV_32FC1 on the 0–255 scale, or RGB8 (CV_8UC3, DESIGN.md §4 order),
// converted to gray here; world_points are the frame's undistorted LiDAR points in W.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "frontend/visual/image_pyramid.hpp"
#include "frontend/visual/photometric_update.hpp"
#include "frontend/visual/pinhole_camera.hpp"
#include "frontend/visual/visual_config.hpp"
#include "frontend/visual/visual_map.hpp"

namespace rmgs::frontend {

class VisualUpdate {
 public:
  // Throws std::invalid_argument on an invalid config or camera (see PinholeCamera).
  // readout_s: the rolling shutter's first to last row time (0: a global shutter).
  VisualUpdate(const VisualConfig& config, const sensors::CameraIntrinsics& intrinsics,
               const core::SE3& T_imu_camera, double readout_s = 0);

  // Builds the pyramid of `image` and runs PhotometricUpdate::update on `belief` (replaced
  // by the posterior only when stats.applied). `depth` is the optional depth image of the
  // frame (CV_32FC1, metres along camera z, ≤ 0 = none, image size; sparse LiDAR depth is
  // fine: a 5×5 window is searched). An empty image, another type, or one whose size differs
  // from the intrinsics' is not used (outcome kNoImage). Never throws on image content.
  // omega_imu: the bias-corrected angular rate at the image time (rad/s, IMU frame), for the
  // rows of a rolling shutter and the online time offset. scheduled_time_correction_s: the
  // camera time correction the belief's stamp was computed with (rolling_shutter.hpp).
  // The camera calibration in the belief is estimated as config.calibration says when
  // estimate_calibration, otherwise held where it is.
  VisualUpdateStats update(const cv::Mat& image, Belief& belief, const cv::Mat& depth = cv::Mat(),
                           const core::Vec3& omega_imu = core::Vec3::Zero(),
                           double scheduled_time_correction_s = 0,
                           bool estimate_calibration = true);

  // Ends the frame: adds map points from world_points at the state x (the belief after
  // update()), see VisualMap::add_frame. Reuses the pyramid of update() when `image` is the
  // same cv::Mat (same data and size) as there, otherwise builds it.
  VisualMapAddStats add_frame(const cv::Mat& image, const NavState& x,
                              const std::vector<core::Vec3>& world_points,
                              const core::Vec3& omega_imu = core::Vec3::Zero(),
                              double scheduled_time_correction_s = 0);

  const VisualMap& map() const { return map_; }
  const PinholeCamera& camera() const { return camera_; }
  const VisualConfig& config() const { return config_; }
  double readout_s() const { return readout_s_; }
  void reset() { map_.clear(); }

 private:
  // False when the image cannot be used; otherwise pyr_ holds its pyramid.
  bool prepare(const cv::Mat& image);

  double readout_s_ = 0;
  VisualConfig config_;
  PinholeCamera camera_;
  VisualMap map_;
  PhotometricUpdate photometric_;
  ImagePyramid pyr_;
  cv::Mat gray_;                     // RGB input converted
  const uchar* pyr_data_ = nullptr;  // the image pyr_ was built from
  cv::Size pyr_size_;
};

}  // namespace rmgs::frontend
