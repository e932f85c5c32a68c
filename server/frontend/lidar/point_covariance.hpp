// Covariance of a LiDAR point from the range/bearing noise model (VoxelMap, FAST-LIVO2) and its
// transport to the world frame with the pose uncertainty of the body. Frames (DESIGN.md §4):
// W world, I IMU/body, L LiDAR; metres; covariances in m².
//
// Noise model. A return is p_L = r·d with range r = |p_L| and unit bearing d. The measured
// range is r + δr, δr ~ N(0, σ_r²); the measured bearing is d rotated by a small angle δb in
// the plane orthogonal to d: d' ≈ d + B δb with B = [b1 b2] an orthonormal basis of d⊥ and
// δb ~ N(0, σ_b² I₂) (σ_b in radians). To first order
//   p' ≈ r d + d δr + r B δb,   so   Σ_L = σ_r² d dᵀ + r² σ_b² B Bᵀ
//                                       = σ_r² d dᵀ + r² σ_b² (I − d dᵀ),
// since B Bᵀ = I − d dᵀ. This is VoxelMap's Σ = σ_r² d dᵀ + A Σ_b Aᵀ with A = r [d]× B (the
// same span; VoxelMap writes sin σ_b for σ_b, equal to 1e-7 relative at these angles).
//
// World transport with the right-perturbation convention of state.hpp (R ⊞ δθ = R Exp(δθ)):
//   p_W = R_WI Exp(δθ) p_I + p_WI + δp ≈ R_WI p_I + p_WI − R_WI [p_I]× δθ + δp,
// so with J = [−R_WI [p_I]×, I] (3×6, w.r.t. [δθ, δp]) and P_pose the [δθ, δp] block of the
// state covariance (rows/cols kRot..kPos+2):
//   Σ_W = R_WI Σ_I R_WIᵀ + J P_pose Jᵀ
//       = R Σ_I Rᵀ + R[p_I]× P_θθ [p_I]×ᵀ Rᵀ + P_pp − R[p_I]× P_θp − P_pθ [p_I]×ᵀ Rᵀ,
// i.e. the brief's R Σ_I Rᵀ + J_R P_rot J_Rᵀ + P_pos plus the rotation/position cross terms.
#pragma once

#include <Eigen/Core>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "core/so3.hpp"
#include "frontend/state.hpp"

namespace rmgs::frontend {

using Mat36 = Eigen::Matrix<double, 3, 6>;

// Range and bearing noise of the LiDAR (1σ).
struct LidarNoise {
  double range_std_m = 0.02;      // FAST-LIVO2 Avia lio.dept_err (PAPER.md: range error 0.02 m)
  double bearing_std_deg = 0.05;  // FAST-LIVO2 Avia lio.beam_err (PAPER.md: bearing 0.05 deg)
};

// Reads `range_std_m` and `bearing_std_deg` of a `lidar_noise` section (absent keys keep the
// defaults) and checks the section has no other keys. Throws core::ConfigError.
LidarNoise parse_lidar_noise(const core::ConfigNode& section);

// Σ_L of a point p_L given in L (m). A point closer than 1 µm has no bearing: σ_r² I.
core::Mat3 lidar_point_covariance(const core::Vec3& p_lidar, const LidarNoise& noise);

// Σ_I of a LiDAR point given in I: p_L = T_imu_lidar⁻¹ p_I, Σ_I = R_IL Σ_L R_ILᵀ. This is the
// measurement covariance of the point, constant while the point's p_I is (cache it per scan).
core::Mat3 imu_point_covariance(const core::Vec3& p_imu, const core::SE3& T_imu_lidar,
                                const LidarNoise& noise);

// ∂p_W/∂[δθ, δp] = [−R_WI [p_I]×, I] for the right perturbation of state.hpp.
Mat36 world_point_pose_jacobian(const core::Vec3& p_imu, const core::SO3& R_world_imu);

// Σ_W = R Σ_I Rᵀ + J P_pose Jᵀ for a point p_I (in I) with measurement covariance Σ_I (in I);
// P_pose is the 6×6 [δθ, δp] block of the state covariance (Belief::P.topLeftCorner<6, 6>()).
core::Mat3 world_point_covariance(const core::Vec3& p_imu, const core::Mat3& cov_imu,
                                  const core::SO3& R_world_imu, const core::Mat6& P_pose);

// Convenience: Σ_W of a point p_I for the belief's pose and covariance.
core::Mat3 world_point_covariance(const core::Vec3& p_imu, const core::SE3& T_imu_lidar,
                                  const LidarNoise& noise, const Belief& belief);

}  // namespace rmgs::frontend
