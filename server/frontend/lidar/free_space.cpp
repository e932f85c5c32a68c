#include "frontend/lidar/free_space.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rmgs::frontend {

void validate(const FreeSpaceConfig& c) {
  const auto bad = [](const std::string& what) {
    throw std::invalid_argument("FreeSpaceConfig: " + what);
  };
  if (c.rays_per_scan < 1 || c.rays_per_scan > 1'000'000) bad("rays_per_scan not in [1, 1e6]");
  if (!(c.margin_m > 0 && c.margin_m <= 10)) bad("margin_m not in (0, 10]");
  if (c.clear_after_scans < 1 || c.clear_after_scans > 1000)
    bad("clear_after_scans not in [1, 1000]");
  if (!(c.max_range_m > 0 && c.max_range_m <= 1e4)) bad("max_range_m not in (0, 1e4]");
}

FreeSpaceConfig parse_free_space_config(const core::ConfigNode& s) {
  FreeSpaceConfig c;
  c.enabled = s.get_or<bool>("enabled", c.enabled);
  c.rays_per_scan = s.get_in_range<int>("rays_per_scan", c.rays_per_scan, 1, 1'000'000);
  c.margin_m = s.get_in_range<double>("margin_m", c.margin_m, 1e-3, 10.0);
  c.clear_after_scans = s.get_in_range<int>("clear_after_scans", c.clear_after_scans, 1, 1000);
  c.max_range_m = s.get_in_range<double>("max_range_m", c.max_range_m, 0.1, 1e4);
  s.check_no_unknown_keys();
  return c;
}

std::vector<FreeSpaceRay> select_free_space_rays(const UndistortedScan& scan,
                                                 const std::vector<ImuPose>& poses,
                                                 const core::SE3& T_imu_lidar, int max_rays) {
  std::vector<FreeSpaceRay> out;
  const std::size_t n = scan.points.size();
  if (n == 0 || poses.empty() || max_rays <= 0) return out;
  const std::size_t m = std::min<std::size_t>(n, static_cast<std::size_t>(max_rays));
  out.reserve(m);
  const core::SE3 T_end_world = imu_pose_at(poses, scan.stamp).inverse();
  const core::Vec3 lidar_in_imu = T_imu_lidar.translation();
  for (std::size_t k = 0; k < m; ++k) {
    const UndistortedPoint& q = scan.points[k * n / m];
    const core::SE3 T_end_t = T_end_world * imu_pose_at(poses, q.stamp);
    out.push_back({T_end_t * lidar_in_imu, q.p_imu});
  }
  return out;
}

std::vector<FreeSpaceRay> to_world(const std::vector<FreeSpaceRay>& rays,
                                   const core::SE3& T_world_imu) {
  std::vector<FreeSpaceRay> out(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i)
    out[i] = {T_world_imu * rays[i].origin, T_world_imu * rays[i].end};
  return out;
}

bool beam_sees_through(const Plane& plane, const core::Vec3& cube_centre, double half_size,
                       const core::Vec3& origin, const core::Vec3& u, double t_end,
                       double margin_m) {
  const double s_origin = plane.normal.dot(origin - plane.centre);
  const double s_end = s_origin + t_end * plane.normal.dot(u);
  // The return must lie on the far side, margin_m beyond the surface.
  if (s_origin * s_end >= 0 || std::abs(s_end) < margin_m) return false;
  const double t_cross = s_origin / (s_origin - s_end) * t_end;
  const core::Vec3 x = origin + t_cross * u;
  if (((x - cube_centre).cwiseAbs().array() > half_size).any()) return false;
  // Within twice the plane's radius (sqrt(λ_max): 0.29 of a filled square's side) of its
  // centre: the patch the points covered, not the whole cube.
  return (x - plane.centre).squaredNorm() <= 4 * plane.radius * plane.radius;
}

}  // namespace rmgs::frontend
