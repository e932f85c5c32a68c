// The simulated camera: renders the scene at each image time from the camera pose, applies
// a slow exposure drift (which the VIO's exposure estimation must absorb), and encodes JPEG.
#pragma once

#include <cstdint>
#include <memory>

#include "core/se3.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"
#include "sim/camera_renderer.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

struct CameraParams {
  sensors::CameraIntrinsics intrinsics;
  double rate_hz = 10;    // FAST-LIVO2 rig: 10 Hz camera, triggered with the LiDAR
  int jpeg_quality = 90;  // cv::imencode quality
  // Exposure factor 1 + A sin(2π t / period) + A/3 sin(2π t / (0.37 period)): a slow,
  // irregular drift of at most ±4A/3 (±20 %).
  double exposure_amplitude = 0.15;
  double exposure_period_s = 23.0;
  int held_out_every = 8;  // image i is held out when (i + 1) % held_out_every == 0
  ShadingParams shading;   // sun, ambient, sky (exposure is overridden per image)
};

class CameraModel {
 public:
  // caster: the scene; must outlive the model. T_imu_camera maps camera (OpenCV) to IMU.
  CameraModel(const RayCaster& caster, const CameraParams& params, const core::SE3& T_imu_camera);
  ~CameraModel();

  sensors::TimeNs period_ns() const;
  double exposure(double t) const;  // the exposure factor at trajectory time t
  bool held_out(std::int64_t index) const {
    return params_.held_out_every > 0 && (index + 1) % params_.held_out_every == 0;
  }

  // Image `index`: stamp = start_stamp + index · period; JPEG bytes.
  sensors::CameraImage capture(const Trajectory& trajectory, sensors::TimeNs start_stamp,
                               std::int64_t index) const;

  const CameraParams& params() const { return params_; }

 private:
  CameraParams params_;
  core::SE3 T_imu_camera_;
  std::unique_ptr<CameraRenderer> renderer_;
};

}  // namespace rmgs::sim
