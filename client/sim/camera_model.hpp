// The simulated camera: renders the scene at each image time from the camera pose, applies
// a slow exposure drift (which the VIO's exposure estimation must absorb), and encodes JPEG.
// With CameraEffects (camera_effects.hpp) it is a rolling-shutter camera with motion blur,
// auto-exposure, vignetting and an over-exposed sky; all zero, it is exactly the ideal one.
#pragma once

#include <cstdint>
#include <memory>

#include "core/se3.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"
#include "sim/camera_effects.hpp"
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
  CameraEffects effects;   // a real camera's effects (issue 19); all 0: the ideal camera
};

class CameraModel {
 public:
  // caster: the scene; must outlive the model. T_imu_camera maps camera (OpenCV) to IMU.
  // Throws core::InputError on out-of-range effects (validate_camera_effects).
  CameraModel(const RayCaster& caster, const CameraParams& params, const core::SE3& T_imu_camera);
  ~CameraModel();

  sensors::TimeNs period_ns() const;
  double exposure(double t) const;  // the exposure factor at trajectory time t
  bool held_out(std::int64_t index) const {
    return params_.held_out_every > 0 && (index + 1) % params_.held_out_every == 0;
  }

  // Image `index`: stamp = start_stamp + index · period; JPEG bytes. The stamp is the
  // exposure instant of the first row (its mid-exposure with motion blur); with a rolling
  // shutter row r is exposed readout · r / height later. Capture in index order: with
  // auto-exposure the controller's gain (the one state the model keeps) carries from one
  // image to the next, so an image depends on the images before it.
  sensors::CameraImage capture(const Trajectory& trajectory, sensors::TimeNs start_stamp,
                               std::int64_t index);
  // The RGB8 image (CV_8UC3, R first) at trajectory time t before JPEG, with the effects
  // (it steps the auto-exposure as capture does).
  cv::Mat develop(const Trajectory& trajectory, double t);

  // The auto-exposure gain of the last image developed, dB (0 without auto-exposure).
  double gain_db() const { return auto_exposure_.gain_db(); }
  // Motion blur's sub-exposures of the last image developed (1: a sharp one).
  int sub_exposures() const { return sub_exposures_; }
  int jpeg_quality() const;  // the quality the images are encoded with

  const CameraParams& params() const { return params_; }

 private:
  // The camera's pose for every row at time t (one pose under a global shutter), and each
  // row's time in `times` (replaced).
  std::vector<core::SE3> row_poses(const Trajectory& trajectory, double t,
                                   std::vector<double>& times) const;
  // Image motion over the exposure at t, pixels: rotation plus translation against a
  // scene 4 m away (kNearestSceneM: the ground at the image bottom).
  double blur_px(const Trajectory& trajectory, double t) const;

  CameraParams params_;
  core::SE3 T_imu_camera_;
  std::unique_ptr<CameraRenderer> renderer_;
  cv::Mat vignetting_;          // CV_32FC3 factors; empty without vignetting
  AutoExposure auto_exposure_;  // the last image's gain; see capture()
  int sub_exposures_ = 1;       // of the last image developed, for the tests
};

}  // namespace rmgs::sim
