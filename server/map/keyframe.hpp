// A keyframe: one selected front-end frame kept for training (or, when held out, for
// evaluation only), with its pose, undistorted image and projected LiDAR depth.
// Container only (DESIGN.md §3); the rules that pick keyframes live in
// mapping/keyframe_policy.hpp.
//
// Invariants (check_consistent() throws std::invalid_argument naming the broken one):
//   - rgb holds width * height * 3 bytes, RGB8 row-major; width, height > 0;
//   - depth is empty (no depth) or holds width * height values, camera z in metres,
//     0 = no return, never negative or non-finite;
//   - a held-out keyframe is never a loopframe (it is never trained on, and a loopframe
//     opens a segment that is trained on).
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"

namespace rmgs::map {

struct Keyframe {
  std::uint64_t id = 0;        // keyframe index: 0, 1, 2, ... over all keyframes of a session
  std::uint64_t frame_id = 0;  // the front-end frame it was taken from
  core::TimeNs stamp = 0;
  core::SE3 T_world_imu;
  core::SE3 T_world_camera;  // = T_world_imu * T_imu_camera, kept so renders need no extrinsic

  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // undistorted RGB8, row-major, 3 per pixel
  std::vector<float> depth;       // camera z (m), 0 = none; empty when there is no depth

  bool held_out = false;      // an evaluation view: never trained on, never a loopframe
  bool is_loopframe = false;  // opens a segment
  std::uint64_t segment_id = 0;

  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
  bool has_depth() const { return !depth.empty(); }

  void check_consistent() const {
    const auto fail = [&](const std::string& what) {
      throw std::invalid_argument("Keyframe " + std::to_string(id) + ": " + what);
    };
    if (width <= 0 || height <= 0) fail("image size must be positive");
    if (rgb.size() != 3 * pixels())
      fail("rgb has " + std::to_string(rgb.size()) + " bytes, expected 3 x " +
           std::to_string(pixels()));
    if (!depth.empty() && depth.size() != pixels())
      fail("depth has " + std::to_string(depth.size()) + " values, expected " +
           std::to_string(pixels()));
    for (const float d : depth)
      if (!std::isfinite(d) || d < 0.f) fail("depth values must be finite and >= 0");
    if (held_out && is_loopframe) fail("a held-out keyframe cannot be a loopframe");
  }
};

}  // namespace rmgs::map
