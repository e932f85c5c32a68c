#include "sim/scene_gaussians.hpp"

#include <algorithm>
#include <cmath>

#include "sim/noise.hpp"

namespace rmgs::sim {
namespace {

constexpr double kShC0 = 0.28209479177387814;  // Y₀₀: colour = C0 · dc + 0.5

// Quaternion (w, x, y, z) of a rotation whose third column is the unit normal n.
Eigen::Vector4f frame_with_z(const Eigen::Vector3d& n) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n);
  return Eigen::Vector4f(q.w(), q.x(), q.y(), q.z());
}

}  // namespace

map::Gaussians sample_scene_gaussians(const RayCaster& caster, const Trajectory& trajectory,
                                      const sensors::CameraIntrinsics& K,
                                      const core::SE3& T_imu_camera, const SceneGaussianParams& p) {
  map::Gaussians out(p.sh_degree);
  const int coeffs = out.sh_coeffs();
  Rng rng(p.seed);
  const std::size_t per_view = (p.count + p.views - 1) / p.views;
  // Mean pixel spacing of the samples: the tangent footprint each Gaussian must cover.
  const double spacing_px = std::sqrt(double(K.width) * K.height / double(per_view));
  const core::SE3 T_world_scene = trajectory.T_scene_world().inverse();
  std::vector<Ray> rays(per_view);
  std::vector<Hit> hits(per_view);
  std::vector<float> sh(coeffs * 3);
  for (int v = 0; v < p.views && out.size() < p.count; ++v) {
    const double t = p.t_begin_s + (p.t_end_s - p.t_begin_s) * (v + 0.5) / p.views;
    const core::SE3 T_scene_cam = trajectory.pose_scene(t) * T_imu_camera;
    // Rays into the sky (or beyond max_range) hit nothing: cast again for the missing ones,
    // so every view gets per_view Gaussians and the total is `count`. 16 batches in a row
    // without a hit end the view (it sees (almost) nothing).
    const std::size_t want = std::min(per_view, p.count - out.size());
    for (std::size_t got = 0, empty = 0; got < want && empty < 16;) {
      rays.resize(want - got);
      hits.resize(rays.size());
      for (auto& r : rays) {
        const double u = rng.uniform() * K.width, w = rng.uniform() * K.height;
        const Eigen::Vector3d d((u - K.cx) / K.fx, (w - K.cy) / K.fy, 1.0);
        r.origin = T_scene_cam.translation().cast<float>();
        r.direction = (T_scene_cam.rotation() * d.normalized()).cast<float>();
        r.max_range = static_cast<float>(p.max_range_m);
      }
      caster.cast(rays.data(), rays.size(), hits.data());
      const std::size_t before = got;
      for (const Hit& h : hits) {
        if (!h.valid) continue;
        const Eigen::Vector3d n = T_world_scene.rotation() * h.normal.cast<double>();
        const Eigen::Vector3d mean = T_world_scene * h.point.cast<double>();
        const double footprint = spacing_px * h.distance / K.fx;
        const float s = static_cast<float>(std::log(0.7 * footprint));
        const Eigen::Vector3f albedo = caster.surface(h, static_cast<float>(footprint)).albedo;
        for (int c = 0; c < 3; ++c)
          sh[c] = static_cast<float>((albedo[c] - 0.5) / kShC0);
        for (int k = 3; k < coeffs * 3; ++k)
          sh[k] = static_cast<float>(0.02 * rng.normal());
        const float logit = std::log(p.opacity / (1.0f - p.opacity));
        out.push_back(mean.cast<float>(), Eigen::Vector3f(s, s, s - 2.3f), frame_with_z(n), logit,
                      sh);
        ++got;
      }
      empty = got == before ? empty + 1 : 0;
    }
  }
  return out;
}

}  // namespace rmgs::sim
