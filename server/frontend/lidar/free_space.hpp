// Free-space evidence for the voxel map of planes: a LiDAR beam that went *through* a mapped
// plane and returned from well behind it says the surface is no longer there (a pedestrian
// or a car that moved on). Planes seen through in clear_after_scans scans without being hit
// in between are removed from the map, and a plane seen through since its last hit is in
// doubt and not matched (voxel_octree.hpp). Positions in W unless said, metres.
//
// Why this rule (docs/frontend.md, "Moving objects"): it needs no model of what moves, it
// only removes what later beams contradict, a static plane is never seen through (its beams
// end on it, within the noise), and the cost is bounded by the number of beams cast.
#pragma once

#include <cstddef>
#include <vector>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "frontend/imu/imu_propagation.hpp"
#include "frontend/imu/undistortion.hpp"
#include "frontend/lidar/plane_fit.hpp"

namespace rmgs::frontend {

struct FreeSpaceConfig {
  bool enabled = true;
  // Beams cast per scan, evenly spaced over the scan (cost bound: each walks the voxels it
  // crosses; 1000 beams of ≤ 40 m at 0.5 m voxels are ≤ 80k hash look-ups).
  int rays_per_scan = 1000;
  // A beam sees through a plane when its return lies at least this far behind it (along the
  // normal): 5× the 2 cm range noise, 2× the 5 cm plane thickness (sqrt(min_eigen_value)).
  // 0.3 m left the faces of a walking box that beams cross at a few degrees (its top).
  double margin_m = 0.1;
  // Scans that must see a plane through, with no hit on it in between, before it is removed.
  int clear_after_scans = 3;
  // Beams are walked up to this range from the sensor (movers far away barely pull).
  double max_range_m = 40.0;
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const FreeSpaceConfig& config);
// Reads a `free_space` section: enabled, rays_per_scan, margin_m, clear_after_scans,
// max_range_m. Unknown keys and out-of-range values are core::ConfigError.
FreeSpaceConfig parse_free_space_config(const core::ConfigNode& section);

// One LiDAR beam: the sensor origin at the point's own time and its return. The frame is the
// caller's (select_free_space_rays gives I at the update time; to_world moves them to W).
struct FreeSpaceRay {
  core::Vec3 origin = core::Vec3::Zero();
  core::Vec3 end = core::Vec3::Zero();
};

// What one map update did with its beams.
struct FreeSpaceStats {
  std::size_t rays = 0;            // beams walked
  std::size_t passes = 0;          // (beam, plane) pairs where the beam saw the plane through
  std::size_t planes_cleared = 0;  // octree leaves emptied
  std::size_t voxels_cleared = 0;  // voxels erased because nothing was left in them
};

// Up to max_rays beams evenly spaced over `scan`'s points (in I at the scan's update time):
// each from the LiDAR origin at the point's own time (from `poses`, the propagation that
// ended at the update time, as undistort_scan used them) to the point. The origin matters at
// speed: at 12 m/s the sensor moves 1.2 m during a 0.1 s scan.
std::vector<FreeSpaceRay> select_free_space_rays(const UndistortedScan& scan,
                                                 const std::vector<ImuPose>& poses,
                                                 const core::SE3& T_imu_lidar, int max_rays);

// The beams moved by T_world_imu (I → W).
std::vector<FreeSpaceRay> to_world(const std::vector<FreeSpaceRay>& rays,
                                   const core::SE3& T_world_imu);

// Whether the beam origin → origin + t_end·u (u unit) crosses `plane` inside the cube
// centre ± half_size, within the plane's radius of its centre (the inner part of the patch,
// so a beam passing beside a surface's edge does not count), and ends at least margin_m
// behind it along the normal.
bool beam_sees_through(const Plane& plane, const core::Vec3& cube_centre, double half_size,
                       const core::Vec3& origin, const core::Vec3& u, double t_end,
                       double margin_m);

}  // namespace rmgs::frontend
