#include <gtest/gtest.h>

#include <memory>

#include "sim/presets.hpp"
#include "sim/scene_gaussians.hpp"

namespace rmgs::sim {
namespace {

TEST(SceneGaussians, FlatGaussiansOnTheSurfacesSeenAlongTheTrajectory) {
  SimPreset preset = make_preset("small_loop");
  const Trajectory traj(preset.trajectory);
  preset.layout.road_centerline = traj.curve().sample(preset.road_sample_spacing_m);
  const Scene scene = build_campus(preset.layout);
  const RayCaster caster(scene);
  SceneGaussianParams p;
  p.count = 3000;
  p.views = 6;
  const map::Gaussians g =
      sample_scene_gaussians(caster, traj, preset.camera.intrinsics, preset.T_imu_camera, p);
  ASSERT_EQ(g.size(), 3000u) << "rays that miss are cast again";
  g.check_consistent();
  EXPECT_EQ(g.sh_degree, 3);
  const core::SE3& T_scene_world = traj.T_scene_world();
  int on_surface = 0;
  for (std::size_t i = 0; i < g.size(); i += 10) {
    const Eigen::Vector4f& q = g.rotations[i];
    const Eigen::Vector3d n = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix().col(2);
    // Thin along the normal: scale_z = scale_xy / 10.
    EXPECT_NEAR(g.log_scales[i].x() - g.log_scales[i].z(), 2.3f, 1e-5f);
    // A ray from just off the surface back along the normal lands on the mean.
    const Eigen::Vector3d m = T_scene_world * g.means[i].cast<double>();
    for (double side : {1.0, -1.0}) {
      Ray r;
      r.origin = (m + side * 0.02 * n).cast<float>();
      r.direction = (-side * n).cast<float>();
      r.max_range = 0.05f;
      const Hit h = caster.cast(r);
      if (h.valid && std::abs(h.distance - 0.02f) < 1e-3f) {
        ++on_surface;
        break;
      }
    }
  }
  EXPECT_GT(on_surface, static_cast<int>(g.size() / 10) * 95 / 100);
  const auto again =
      sample_scene_gaussians(caster, traj, preset.camera.intrinsics, preset.T_imu_camera, p);
  EXPECT_EQ(again.means, g.means) << "deterministic per seed";
}

}  // namespace
}  // namespace rmgs::sim
