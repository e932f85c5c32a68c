// Shared by the tile codec tests: random Gaussians inside one tile and the quantization
// error measures.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "core/angle_between.hpp"
#include "map/gaussians.hpp"
#include "storage/tile_codec.hpp"

namespace rmgs_tile_test {

using rmgs::map::Gaussians;
using rmgs::storage::TileKey;

// `n` Gaussians with means uniform in tile `key` of size `s`, log-scales in [-6, -1],
// uniform random rotations (scaled by a random norm: the codec normalizes), opacity logits
// in [-6, 6] (saturating both ends), DC colours a little beyond [0, 1] (clamped) and SH 1
// of magnitude up to 0.3 when `degree` >= 1.
inline Gaussians random_tile(const TileKey& key, float s, std::size_t n, int degree,
                             unsigned seed) {
  Gaussians g(degree);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  auto u = [&](double a, double b) { return float(a + (b - a) * u01(rng)); };
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f local(u(0, 1), u(0, 1), u(0, 1));
    const Eigen::Vector3f mean =
        (Eigen::Vector3f(float(key.x), float(key.y), float(key.z)) + local) * s;
    Eigen::Vector4f q(normal(rng), normal(rng), normal(rng), normal(rng));
    q *= u(0.5, 2.0) / q.norm();
    std::vector<float> sh(g.sh_coeffs() * 3, 0.0f);
    for (int c = 0; c < 3; ++c)
      sh[c] = float((u(-0.1, 1.1) - 0.5) / rmgs::map::kShC0);
    for (std::size_t c = 3; c < sh.size(); ++c)
      sh[c] = u(-0.3, 0.3);
    g.push_back(mean, Eigen::Vector3f(u(-6, -1), u(-6, -1), u(-6, -1)), q, u(-6, 6), sh);
  }
  return g;
}

// The rotation angle (rad) between two quaternions w,x,y,z of any norm and sign (atan2:
// 2 acos of the dot product resolved nothing below ~3e-8 rad).
inline double quaternion_angle(const Eigen::Vector4f& a, const Eigen::Vector4f& b) {
  return rmgs::core::angle_between(rmgs::core::so3_from_wxyz(a), rmgs::core::so3_from_wxyz(b));
}

inline double clamp01(double v) {
  return std::clamp(v, 0.0, 1.0);
}
inline double sigmoid(double v) {
  return 1.0 / (1.0 + std::exp(-v));
}

}  // namespace rmgs_tile_test
