// What the front-end hands the mapping back-end at every update (a camera frame in livo
// mode, a scan end in lio mode). Frames and units follow DESIGN.md §4.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"

namespace rmgs::frontend {

// An undistorted LiDAR point in W with its colour from the frame's image and its world
// covariance (measurement and pose uncertainty, m²).
struct FramePoint {
  core::Vec3 p_world = core::Vec3::Zero();
  core::Mat3 cov_world = core::Mat3::Zero();
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
  bool colored = false;  // false: outside the image, occluded, or no image
  float intensity = 0;
};

// Wall time of each stage of one update, ms.
struct FrameTiming {
  double propagate = 0, undistort = 0, lio = 0, visual = 0, map = 0, image = 0, output = 0;
  FrameTiming& operator+=(const FrameTiming& o) {
    propagate += o.propagate, undistort += o.undistort, lio += o.lio, visual += o.visual;
    map += o.map, image += o.image, output += o.output;
    return *this;
  }
};

struct FrontendFrame {
  std::uint64_t frame_id = 0;  // 0, 1, 2, ... in update order
  core::TimeNs stamp = 0;      // the update time (the image's stamp on the IMU clock)
  core::SE3 T_world_imu;
  core::Mat6 pose_cov = core::Mat6::Identity();  // of [δθ, δp] (state.hpp), rad², m²
  core::Vec3 v_world = core::Vec3::Zero();
  std::vector<FramePoint> points;

  // Camera (livo mode): the undistorted RGB8 image (row-major, 3 per pixel) and the LiDAR
  // depth image (camera z, m; 0 = no return), both width × height; empty without a camera.
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::vector<float> depth;
  bool held_out = false;  // an evaluation view: never trained on
  // The camera in I at `stamp` for this image: the online calibration's extrinsic, moved by
  // the motion over the image's remaining time offset (sensors.yaml's extrinsic when the
  // calibration is not estimated). T_world_camera = T_world_imu · T_imu_camera.
  core::SE3 T_imu_camera;

  // Per-update outcome.
  bool lio_accepted = false;
  std::size_t lio_downweighted = 0;  // rows beyond lio.robust_sigma (moving objects, outliers)
  bool visual_applied = false;
  bool recovered = false;  // divergence was detected and the state reset to the last good one
  std::string note;        // why an update was rejected, empty otherwise
  FrameTiming timing;
};

}  // namespace rmgs::frontend
