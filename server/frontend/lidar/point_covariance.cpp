#include "frontend/lidar/point_covariance.hpp"

#include <cmath>

namespace rmgs::frontend {

static_assert(kPos == kRot + 3, "the [δθ, δp] block of the state covariance must be contiguous");

LidarNoise parse_lidar_noise(const core::ConfigNode& s) {
  LidarNoise n;
  n.range_std_m = s.get_in_range<double>("range_std_m", n.range_std_m, 0.0, 10.0);
  n.bearing_std_deg = s.get_in_range<double>("bearing_std_deg", n.bearing_std_deg, 0.0, 10.0);
  s.check_no_unknown_keys();
  return n;
}

core::Mat3 lidar_point_covariance(const core::Vec3& p_lidar, const LidarNoise& noise) {
  const double var_r = noise.range_std_m * noise.range_std_m;
  const double r = p_lidar.norm();
  if (r < 1e-6) return var_r * core::Mat3::Identity();
  const double sigma_b = noise.bearing_std_deg * (M_PI / 180.0);
  const double var_t = r * r * sigma_b * sigma_b;  // tangential variance, per bearing axis
  const core::Vec3 d = p_lidar / r;
  // σ_r² d dᵀ + r² σ_b² (I − d dᵀ)
  core::Mat3 S = (var_r - var_t) * (d * d.transpose());
  S.diagonal().array() += var_t;
  return S;
}

core::Mat3 imu_point_covariance(const core::Vec3& p_imu, const core::SE3& T_imu_lidar,
                                const LidarNoise& noise) {
  const core::Mat3 R_il = T_imu_lidar.rotation().matrix();
  const core::Vec3 p_lidar = R_il.transpose() * (p_imu - T_imu_lidar.translation());
  return R_il * lidar_point_covariance(p_lidar, noise) * R_il.transpose();
}

Mat36 world_point_pose_jacobian(const core::Vec3& p_imu, const core::SO3& R_world_imu) {
  Mat36 J;
  J.leftCols<3>() = -R_world_imu.matrix() * core::hat(p_imu);
  J.rightCols<3>().setIdentity();
  return J;
}

core::Mat3 world_point_covariance(const core::Vec3& p_imu, const core::Mat3& cov_imu,
                                  const core::SO3& R_world_imu, const core::Mat6& P_pose) {
  const core::Mat3 R = R_world_imu.matrix();
  const core::Mat3 A = -R * core::hat(p_imu);  // ∂p_W/∂δθ
  const auto Ptt = P_pose.topLeftCorner<3, 3>();
  const auto Ptp = P_pose.topRightCorner<3, 3>();
  const auto Ppp = P_pose.bottomRightCorner<3, 3>();
  const core::Mat3 cross = A * Ptp;
  core::Mat3 S =
      R * cov_imu * R.transpose() + A * Ptt * A.transpose() + Ppp + cross + cross.transpose();
  return 0.5 * (S + S.transpose());
}

core::Mat3 world_point_covariance(const core::Vec3& p_imu, const core::SE3& T_imu_lidar,
                                  const LidarNoise& noise, const Belief& belief) {
  const core::Mat6 P_pose = belief.P.block<6, 6>(kRot, kRot);
  return world_point_covariance(p_imu, imu_point_covariance(p_imu, T_imu_lidar, noise),
                                belief.x.R_world_imu, P_pose);
}

}  // namespace rmgs::frontend
