// A small ray-cast renderer for the visual-update tests: textured rectangles (value-noise
// texture fixed to the plane, so it moves rigidly with the scene) seen by an undistorted
// pinhole camera. Images are CV_8UC1 (0–255), depth CV_32FC1 (metres along camera z).
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <vector>

#include "core/se3.hpp"
#include "frontend/state.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::frontend::visual_test {

using core::Vec3;

// A rectangle o + s·e1 + t·e2, s ∈ [0, len1], t ∈ [0, len2], textured with value noise of
// seed `seed` (textured false: uniform grey).
struct TexturedRect {
  Vec3 o, e1, e2;  // e1, e2 orthonormal
  double len1 = 1, len2 = 1;
  std::uint32_t seed = 1;
  bool textured = true;
};

inline double lattice_value(std::int64_t i, std::int64_t j, std::uint32_t seed) {
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                    static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^ seed * 0x165667B1ull;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  return double(h & 0xFFFF) / 32767.5 - 1.0;  // [−1, 1]
}

// Smooth (C¹) value noise of cell size `cell` metres at plane coordinates (s, t).
inline double value_noise(double s, double t, double cell, std::uint32_t seed) {
  const double x = s / cell, y = t / cell;
  const double fx = std::floor(x), fy = std::floor(y);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const double a = x - fx, b = y - fy;
  const double wa = a * a * (3 - 2 * a), wb = b * b * (3 - 2 * b);
  const double v00 = lattice_value(i, j, seed), v10 = lattice_value(i + 1, j, seed);
  const double v01 = lattice_value(i, j + 1, seed), v11 = lattice_value(i + 1, j + 1, seed);
  return (1 - wb) * ((1 - wa) * v00 + wa * v10) + wb * ((1 - wa) * v01 + wa * v11);
}

// Radiance of a rectangle at (s, t): 110 ± 80, three octaves (0.16, 0.08, 0.04 m cells).
inline double radiance(const TexturedRect& r, double s, double t) {
  if (!r.textured) return 110.0;
  const double v = value_noise(s, t, 0.16, r.seed) + 0.6 * value_noise(s, t, 0.08, r.seed + 7) +
                   0.35 * value_noise(s, t, 0.04, r.seed + 13);
  return 110.0 + 80.0 * std::clamp(1.3 * v / 1.95, -1.0, 1.0);
}

struct Scene {
  std::vector<TexturedRect> rects;
  double background = 60;  // radiance where no rectangle is hit
};

// Ray casting from one origin: per-rectangle constants precomputed.
class RayCaster {
 public:
  RayCaster(const Scene& scene, const Vec3& origin) : scene_(scene) {
    for (const TexturedRect& r : scene.rects) {
      const Vec3 n = r.e1.cross(r.e2);
      pre_.push_back({n, n.dot(r.o - origin), origin - r.o});
    }
  }
  // Nearest hit along origin + λ d (λ > 0): λ and radiance (background and false if none).
  bool cast(const Vec3& d, double* lambda, double* value) const {
    double best = std::numeric_limits<double>::infinity(), bs = 0, bt = 0;
    const TexturedRect* hit = nullptr;
    for (std::size_t i = 0; i < pre_.size(); ++i) {
      const double den = pre_[i].n.dot(d);
      if (std::abs(den) < 1e-12) continue;
      const double l = pre_[i].c / den;
      if (!(l > 1e-6 && l < best)) continue;
      const TexturedRect& r = scene_.rects[i];
      const Vec3 q = pre_[i].oo + l * d;
      const double s = q.dot(r.e1), t = q.dot(r.e2);
      if (s < 0 || s > r.len1 || t < 0 || t > r.len2) continue;
      best = l, bs = s, bt = t, hit = &r;
    }
    *lambda = best;
    *value = hit ? radiance(*hit, bs, bt) : scene_.background;
    return hit != nullptr;
  }

 private:
  struct Pre {
    Vec3 n;
    double c;  // n·(r.o − origin)
    Vec3 oo;   // origin − r.o
  };
  const Scene& scene_;
  std::vector<Pre> pre_;
};

struct RenderOut {
  cv::Mat image;  // CV_8UC1
  cv::Mat depth;  // CV_32FC1, 0 where nothing was hit
};

// Renders the scene for camera pose T_world_camera with intrinsics K, each pixel the mean of
// 2×2 rays over its area (the sensor's integration: texture edges do not alias);
// intensities are radiance × gain, rounded and clamped to [0, 255]. Depth is the nearest of
// the four rays' camera depths (0 where none hit).
inline RenderOut render(const Scene& scene, const sensors::CameraIntrinsics& K,
                        const core::SE3& T_world_camera, double gain = 1.0) {
  RenderOut out;
  out.image.create(int(K.height), int(K.width), CV_8UC1);
  out.depth.create(int(K.height), int(K.width), CV_32FC1);
  const core::Mat3 R = T_world_camera.rotation().matrix();
  const RayCaster caster(scene, T_world_camera.translation());
  for (int y = 0; y < out.image.rows; ++y) {
    auto* row = out.image.ptr<std::uint8_t>(y);
    auto* drow = out.depth.ptr<float>(y);
    for (int x = 0; x < out.image.cols; ++x) {
      double sum = 0, depth = std::numeric_limits<double>::infinity();
      for (double dy : {-0.25, 0.25})
        for (double dx : {-0.25, 0.25}) {
          double l = 0, v = 0;
          // d_c.z = 1: λ is the camera depth.
          caster.cast(R * Vec3((x + dx - K.cx) / K.fx, (y + dy - K.cy) / K.fy, 1.0), &l, &v);
          sum += 0.25 * v;
          depth = std::min(depth, l);
        }
      row[x] = static_cast<std::uint8_t>(std::clamp(std::lround(sum * gain), 0l, 255l));
      drow[x] = std::isfinite(depth) ? static_cast<float>(depth) : 0.0f;
    }
  }
  return out;
}

// "LiDAR" points: the surface points (W) hit by one ray per step×step pixel block, at a
// pseudo-random position inside the block (LiDAR points fall anywhere between pixels).
inline std::vector<Vec3> surface_points(const Scene& scene, const sensors::CameraIntrinsics& K,
                                        const core::SE3& T_world_camera, int step) {
  std::vector<Vec3> pts;
  const core::Mat3 R = T_world_camera.rotation().matrix();
  const Vec3 o = T_world_camera.translation();
  const RayCaster caster(scene, o);
  for (int y = 0; y + step <= int(K.height); y += step)
    for (int x = 0; x + step <= int(K.width); x += step) {
      const double jx = 0.5 * (lattice_value(x, y, 77) + 1) * (step - 1);
      const double jy = 0.5 * (lattice_value(x, y, 78) + 1) * (step - 1);
      const Vec3 d = R * Vec3((x + jx - K.cx) / K.fx, (y + jy - K.cy) / K.fy, 1.0);
      double l = 0, v = 0;
      if (caster.cast(d, &l, &v)) pts.push_back(o + l * d);
    }
  return pts;
}

// Axis-aligned rectangle helpers (W, z up).
inline TexturedRect wall_x(double x, double y0, double y1, double z0, double z1,
                           std::uint32_t seed) {  // the plane x = const
  return {Vec3(x, y0, z0), Vec3::UnitY(), Vec3::UnitZ(), y1 - y0, z1 - z0, seed, true};
}
inline TexturedRect wall_y(double y, double x0, double x1, double z0, double z1,
                           std::uint32_t seed) {  // the plane y = const
  return {Vec3(x0, y, z0), Vec3::UnitX(), Vec3::UnitZ(), x1 - x0, z1 - z0, seed, true};
}
inline TexturedRect slab_z(double z, double x0, double x1, double y0, double y1,
                           std::uint32_t seed) {  // the plane z = const
  return {Vec3(x0, y0, z), Vec3::UnitX(), Vec3::UnitY(), x1 - x0, y1 - y0, seed, true};
}

// The test rig: 640×480, f = 450 px; IMU x forward, z up; the camera looks along IMU x
// (camera x = −IMU y, camera y = −IMU z) and sits 5 cm ahead, 2 cm left, 3 cm below.
inline sensors::CameraIntrinsics rig_intrinsics() {
  sensors::CameraIntrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 450;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}
inline core::SE3 rig_T_imu_camera() {
  core::Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  return core::SE3(core::SO3::from_matrix(R), Vec3(0.05, 0.02, -0.03));
}
inline core::SE3 camera_pose(const NavState& x) {
  return x.T_world_imu() * rig_T_imu_camera();
}

// A room in front of the IMU origin (looking +x): walls at x = 5, y = ±3, floor, ceiling and
// a box face at x = 2.5.
inline Scene room_scene() {
  Scene s;
  s.rects = {wall_x(5, -5, 5, -2, 3, 1),   wall_y(3, -1, 6, -2, 3, 2),
             wall_y(-3, -1, 6, -2, 3, 3),  slab_z(-1.5, -1, 6, -3, 3, 4),
             slab_z(2.5, -1, 6, -3, 3, 6), wall_x(2.5, -1.5, -0.5, -1.0, 0.2, 5)};
  return s;
}

// A corridor along +x: textured walls at y = ±1.2, floor z = −1, ceiling z = 1.5, and an
// untextured end wall at x = 40: point-to-plane geometry leaves x unconstrained.
inline Scene corridor_scene() {
  Scene s;
  s.rects = {wall_y(1.2, -2, 40, -1, 1.5, 11), wall_y(-1.2, -2, 40, -1, 1.5, 12),
             slab_z(-1, -2, 40, -1.2, 1.2, 13), slab_z(1.5, -2, 40, -1.2, 1.2, 14),
             wall_x(40, -1.2, 1.2, -1, 1.5, 15)};
  s.rects.back().textured = false;
  return s;
}

inline NavState state_at(const Vec3& p, const Vec3& rotvec, double inv_exposure = 1.0) {
  NavState x;
  x.R_world_imu = core::SO3::exp(rotvec);
  x.p_world_imu = p;
  x.inv_exposure = inv_exposure;
  return x;
}

// A diagonal prior covariance: rotation σ (rad), position σ (m, per axis), exposure σ; the
// rest small.
inline StateCov prior_cov(double sig_rot, const Vec3& sig_pos, double sig_expo) {
  StateVec d;
  d.setConstant(1e-6);
  d.segment<3>(kRot).setConstant(sig_rot * sig_rot);
  d.segment<3>(kPos) = sig_pos.cwiseProduct(sig_pos);
  d.segment<3>(kVel).setConstant(0.01);
  d(kExpo) = sig_expo * sig_expo;
  return d.asDiagonal();
}

// Position and rotation (rad) error of a against b.
inline double pos_err(const NavState& a, const NavState& b) {
  return (a.p_world_imu - b.p_world_imu).norm();
}
inline double rot_err(const NavState& a, const NavState& b) {
  return a.R_world_imu.boxminus(b.R_world_imu).norm();
}

}  // namespace rmgs::frontend::visual_test
