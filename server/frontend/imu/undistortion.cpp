#include "frontend/imu/undistortion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rmgs::frontend {
namespace {

// Index of the last pose at or before t, or 0 when t precedes them all.
std::size_t segment_of(const std::vector<ImuPose>& poses, core::TimeNs t) {
  const auto it = std::upper_bound(poses.begin(), poses.end(), t,
                                   [](core::TimeNs v, const ImuPose& p) { return v < p.stamp; });
  return it == poses.begin() ? 0 : static_cast<std::size_t>(it - poses.begin()) - 1;
}

core::SE3 pose_in_segment(const ImuPose& a, core::TimeNs t) {
  const double tau = core::to_seconds(t - a.stamp);
  const core::SO3 R = a.R_world_imu * core::SO3::exp(tau * a.angvel_imu);
  const core::Vec3 p = a.p_world_imu + a.v_world * tau + 0.5 * tau * tau * a.acc_world;
  return core::SE3(R, p);
}

void check_poses(const std::vector<ImuPose>& poses) {
  if (poses.empty()) throw std::invalid_argument("undistortion: no IMU poses");
  for (std::size_t i = 1; i < poses.size(); ++i)
    if (poses[i].stamp < poses[i - 1].stamp)
      throw std::invalid_argument("undistortion: IMU poses out of time order");
}

}  // namespace

UndistortionConfig undistortion_config_from(const sensors::SensorConfig& c) {
  UndistortionConfig u;
  u.T_imu_lidar = c.T_imu_lidar;
  u.lidar_time_offset_ns = c.lidar_time_offset_ns;
  u.blind_range_m = c.lidar_blind_range_m;
  return u;
}

core::SE3 imu_pose_at(const std::vector<ImuPose>& poses, core::TimeNs t) {
  check_poses(poses);
  return pose_in_segment(poses[segment_of(poses, t)], t);
}

UndistortedScan undistort_scan(const sensors::LidarScan& scan, const std::vector<ImuPose>& poses,
                               core::TimeNs update_time, const UndistortionConfig& c) {
  check_poses(poses);
  UndistortedScan out;
  out.stamp = update_time;
  out.points.reserve(scan.points.size());
  const core::SE3 T_end_world = imu_pose_at(poses, update_time).inverse();
  const double blind2 = c.blind_range_m * c.blind_range_m;
  const core::TimeNs first = poses.front().stamp, last = poses.back().stamp;
  for (const auto& lp : scan.points) {
    const core::Vec3 p_l(lp.x, lp.y, lp.z);
    if (!p_l.allFinite() || (lp.x == 0.f && lp.y == 0.f && lp.z == 0.f)) {
      ++out.dropped_zero;
      continue;
    }
    if (p_l.squaredNorm() < blind2) {
      ++out.dropped_blind;
      continue;
    }
    UndistortedPoint q;
    q.stamp = scan.stamp + static_cast<core::TimeNs>(lp.offset_ns) + c.lidar_time_offset_ns;
    q.intensity = lp.intensity;
    if (q.stamp < first || q.stamp > last) ++out.extrapolated;
    const core::SE3 T_world_imu_t = pose_in_segment(poses[segment_of(poses, q.stamp)], q.stamp);
    q.p_imu = T_end_world * (T_world_imu_t * (c.T_imu_lidar * p_l));
    out.points.push_back(q);
  }
  return out;
}

}  // namespace rmgs::frontend
