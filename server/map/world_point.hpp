// A coloured world point with its world covariance: what the front-end's frames carry into
// the mapping back-end (the service converts front-end frames to these).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace rmgs::map {

struct WorldPoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();    // position in W, m
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // covariance of p in W (measurement + pose), m²
  std::array<uint8_t, 3> rgb{{0, 0, 0}};          // colour, 8-bit RGB
  bool colored = false;                           // false: no camera saw it, rgb is meaningless
};

}  // namespace rmgs::map
