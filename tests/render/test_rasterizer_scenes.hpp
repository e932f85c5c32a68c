// Random scenes shared by the rasterizer tests (not a test source itself: the glob takes
// test_*.cpp only).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "core/se3.hpp"
#include "map/bounds.hpp"
#include "map/gaussians.hpp"
#include "render/camera.hpp"

namespace rmgs::render::test {

// A camera looking along a slightly rotated axis from a shifted position.
inline Camera make_camera(int w, int h, double f = 0) {
  Camera cam;
  cam.width = w;
  cam.height = h;
  cam.fx = f > 0 ? f : 1.0 * w;
  cam.fy = cam.fx * 1.05;
  cam.cx = 0.5 * (w - 1) + 0.7;
  cam.cy = 0.5 * (h - 1) - 0.4;
  const core::SE3 T_world_camera(core::SO3::exp(core::Vec3(0.1, -0.2, 0.05)),
                                 core::Vec3(0.3, -0.2, 0.5));
  cam.T_camera_world = T_world_camera.inverse();
  cam.near_m = 0.2;
  cam.far_m = 100;
  return cam;
}

// A pinhole camera at `eye` looking at `target` (render::look_at): focal 0.9 w pixels,
// principal point at the image centre.
inline Camera look_at_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, int w,
                             int h) {
  Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 0.9 * w;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  c.T_camera_world = look_at(eye, target);
  return c;
}

// Camera k of n around a map: azimuth k/n of a turn, elevation 0.6 rad (odd k) or -0.3 rad,
// 2.2 radii from the centre of its bounds, looking at it.
inline Camera orbit_camera(const map::Bounds& b, int k, int n, int w, int h) {
  const double az = 2 * M_PI * k / n, el = k % 2 ? 0.6 : -0.3;
  const Eigen::Vector3d dir(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el));
  return look_at_camera(b.centre + 2.2 * b.radius * dir, b.centre, w, h);
}

struct SceneParams {
  int n = 12;
  int sh_degree = 3;
  double z_min = 2, z_max = 6;
  double xy_spread = 0.45;                    // |x/z|, |y/z| bound in the camera frame
  double scale_min = 0.08, scale_max = 0.35;  // metres
  double opacity_min = 0.2, opacity_max = 0.6;
  double sh_rest = 0.15;  // |higher-order SH coefficient| bound
};

// Gaussians placed in the camera frustum (world frame), random anisotropic shapes,
// unnormalized rotations and SH of the given degree.
inline map::GaussiansT<double> random_scene(const Camera& cam, const SceneParams& sp,
                                            unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  const auto uni = [&](double a, double b) { return a + (b - a) * U(rng); };
  map::GaussiansT<double> g(sp.sh_degree);
  const core::SE3 T_world_camera = cam.T_camera_world.inverse();
  const int K = g.sh_coeffs();
  for (int i = 0; i < sp.n; ++i) {
    const double z = uni(sp.z_min, sp.z_max);
    const core::Vec3 pc(uni(-sp.xy_spread, sp.xy_spread) * z, uni(-sp.xy_spread, sp.xy_spread) * z,
                        z);
    const Eigen::Vector3d ls(std::log(uni(sp.scale_min, sp.scale_max)),
                             std::log(uni(sp.scale_min, sp.scale_max)),
                             std::log(uni(sp.scale_min, sp.scale_max)));
    Eigen::Vector4d q(uni(-1, 1), uni(-1, 1), uni(-1, 1), uni(-1, 1));
    q *= uni(0.5, 2.0) / q.norm();
    const double o = uni(sp.opacity_min, sp.opacity_max);
    std::vector<double> sh(K * 3);
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c)
        sh[k * 3 + c] = k == 0 ? uni(-0.8, 1.5) : uni(-sp.sh_rest, sp.sh_rest);
    g.push_back(T_world_camera * pc, ls, q, std::log(o / (1 - o)), sh);
  }
  return g;
}

// max |a - b| / max |b| over two arrays of the same layout, float against double (flat
// element order): the relative error of a whole output or gradient array.
template <class VF, class VD>
double rel_err(const VF& a, const VD& b) {
  const auto* fa = reinterpret_cast<const float*>(a.data());
  const auto* db = reinterpret_cast<const double*>(b.data());
  const std::size_t n = a.size() * sizeof(typename VF::value_type) / sizeof(float);
  double num = 0, den = 1e-12;
  for (std::size_t i = 0; i < n; ++i) {
    num = std::max(num, std::abs(double(fa[i]) - db[i]));
    den = std::max(den, std::abs(db[i]));
  }
  return num / den;
}

}  // namespace rmgs::render::test
