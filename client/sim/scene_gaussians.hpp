// Gaussians sampled on the simulator's scene surfaces, as a map built from the views along a
// trajectory would hold them: a realistic, reproducible input for rasterizer benchmarks and
// mapping tests (a "ground-truth" splat map of the scene).
#pragma once

#include <cstdint>

#include "map/gaussians.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/ray_caster.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

struct SceneGaussianParams {
  std::size_t count = 100000;  // Gaussians in total (fewer only if a view sees nothing)
  int views = 40;              // viewpoints spread evenly over [t_begin_s, t_end_s]
  double t_begin_s = 0;        // trajectory time of the first view
  double t_end_s = 30;         // and of the last
  double max_range_m = 60;     // hits farther than this are not used
  int sh_degree = 3;           // higher coefficients small and random
  float opacity = 0.8f;
  std::uint64_t seed = 7;
};

// Casts rays through random pixels of the camera at `views` poses along the trajectory
// (camera pose = T_world_imu(t) · T_imu_camera) until each view has count / views hits
// (rays that miss are cast again), and puts one flat Gaussian at each hit: mean on the
// surface (world frame), thin along the normal, tangent size matched to the sample spacing
// so neighbours overlap, DC colour from the surface albedo.
map::Gaussians sample_scene_gaussians(const RayCaster& caster, const Trajectory& trajectory,
                                      const sensors::CameraIntrinsics& camera,
                                      const core::SE3& T_imu_camera,
                                      const SceneGaussianParams& params);

}  // namespace rmgs::sim
