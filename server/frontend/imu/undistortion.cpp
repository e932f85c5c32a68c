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

namespace {

// One pose's motion expressed in the update-time frame E: for τ = t - t0,
//   p_E(τ) = A Exp(ω τ) p_I + b + c τ + d τ²
// with A = R_Eᵀ R_k, b = R_Eᵀ (p_k - p_E), c = R_Eᵀ v_k, d = ½ R_Eᵀ a_W; Exp(ω τ) x by
// Rodrigues on ω directly, so a point costs one sin/cos pair and no quaternion algebra.
struct SegmentInEnd {
  core::TimeNs t0 = 0;
  core::Mat3 A;
  core::Vec3 b, c, d, w;
  double w_norm = 0;

  core::Vec3 apply(const core::Vec3& p_imu, core::TimeNs t) const {
    const double tau = core::to_seconds(t - t0);
    const core::Vec3 wx = w.cross(p_imu);
    double s1, s2;  // sin(|ω|τ)/|ω| and (1 - cos(|ω|τ))/|ω|²
    const double th = w_norm * tau;
    if (std::abs(th) < 1e-4) {
      s1 = tau * (1.0 - th * th / 6.0);
      s2 = 0.5 * tau * tau * (1.0 - th * th / 12.0);
    } else {
      s1 = std::sin(th) / w_norm;
      s2 = (1.0 - std::cos(th)) / (w_norm * w_norm);
    }
    const core::Vec3 rotated = p_imu + s1 * wx + s2 * w.cross(wx);
    return A * rotated + b + tau * (c + tau * d);
  }
};

}  // namespace

UndistortedScan undistort_scan(const sensors::LidarScan& scan, const std::vector<ImuPose>& poses,
                               core::TimeNs update_time, const UndistortionConfig& c) {
  check_poses(poses);
  UndistortedScan out;
  out.stamp = update_time;
  out.points.reserve(scan.points.size());
  const core::SE3 T_world_end = imu_pose_at(poses, update_time);
  const core::Mat3 Rt_end = T_world_end.rotation().matrix().transpose();
  std::vector<SegmentInEnd> segments(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const ImuPose& q = poses[k];
    SegmentInEnd& g = segments[k];
    g.t0 = q.stamp;
    g.A = Rt_end * q.R_world_imu.matrix();
    g.b = Rt_end * (q.p_world_imu - T_world_end.translation());
    g.c = Rt_end * q.v_world;
    g.d = 0.5 * (Rt_end * q.acc_world);
    g.w = q.angvel_imu;
    g.w_norm = q.angvel_imu.norm();
  }
  const core::Mat3 R_il = c.T_imu_lidar.rotation().matrix();
  const core::Vec3 t_il = c.T_imu_lidar.translation();
  const double blind2 = c.blind_range_m * c.blind_range_m;
  const core::TimeNs first = poses.front().stamp, last = poses.back().stamp;
  std::size_t k = 0;  // the segment of the previous point: points come nearly in time order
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
    const bool in_k =
        poses[k].stamp <= q.stamp && (k + 1 == poses.size() || q.stamp < poses[k + 1].stamp);
    if (!in_k) k = segment_of(poses, q.stamp);
    q.p_imu = segments[k].apply(R_il * p_l + t_il, q.stamp);
    out.points.push_back(q);
  }
  return out;
}

}  // namespace rmgs::frontend
