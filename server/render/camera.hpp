// A pinhole view for rendering and training: undistorted images (the front-end undistorts
// camera images before they become training views), OpenCV camera frame (x right, y down,
// z forward). Pixel centres are at integer coordinates, as in OpenCV: a point projects to
// u = fx x/z + cx, v = fy y/z + cy, and pixel (u, v) is sampled at exactly (u, v).
#pragma once

#include "core/se3.hpp"

namespace rmgs::render {

struct Camera {
  int width = 0;                          // pixels
  int height = 0;                         // pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  core::SE3 T_camera_world;               // maps world points into the camera frame
  double near_m = 0.01;                   // Gaussians with camera z below this contribute nothing
  double far_m = 1000.0;

  // Throws std::invalid_argument on a non-positive size or focal length.
  void check() const;
};

// T_camera_world of a camera at `eye` (world, metres) whose optical axis points at
// `target`, with image "down" towards -z of the world (z up); for a view straight up or
// down, world x is the image's right.
core::SE3 look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

}  // namespace rmgs::render
