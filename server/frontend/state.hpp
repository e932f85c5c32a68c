// The IESKF state of the front-end: FAST-LIVO2's state (the IMU pose in the world,
// velocity, biases, gravity and the camera's inverse exposure time) extended by the online
// camera calibration (issue 19): a correction of the camera–IMU extrinsic and of the camera's
// time offset to the values of sensors.yaml. Frames and units follow DESIGN.md §4: W is
// gravity aligned (z up), I the IMU body frame, C the camera; SI units throughout.
#pragma once

#include <Eigen/Core>

#include "core/se3.hpp"
#include "core/so3.hpp"
#include "core/time.hpp"

namespace rmgs::frontend {

// Error-state layout: [δθ, δp, δv, δbg, δba, δg, δτ, δφc, δtc, δdt, δφl, δtl], 32
// dimensions. The rotation errors are on the right (R ⊞ δθ = R Exp(δθ)); the others are
// additive. [δφc, δtc, δdt] is the camera calibration, moved only when the visual update
// estimates it (camera_calibration.hpp); [δφl, δtl] the LiDAR–IMU extrinsic, moved only when
// the LiDAR update estimates it (lio_update.hpp). IMU propagation leaves both constant.
inline constexpr int kStateDim = 32;
inline constexpr int kRot = 0, kPos = 3, kVel = 6, kBg = 9, kBa = 12, kGrav = 15, kExpo = 18;
inline constexpr int kCamRot = 19, kCamPos = 22, kCamTime = 25;
inline constexpr int kCamDim = 7;  // the calibration block [δφc, δtc, δdt] from kCamRot on
inline constexpr int kLidRot = 26, kLidPos = 29;
// The variance of calibration parts that are not estimated: no update acts on them, so they
// never move; a tiny variance keeps P positive definite.
inline constexpr double kFixedCalibrationVariance = 1e-14;

using StateVec = Eigen::Matrix<double, kStateDim, 1>;
using StateCov = Eigen::Matrix<double, kStateDim, kStateDim>;

struct NavState {
  core::TimeNs stamp = 0;
  core::SO3 R_world_imu;                            // orientation of I in W
  core::Vec3 p_world_imu = core::Vec3::Zero();      // position of I in W, m
  core::Vec3 v_world = core::Vec3::Zero();          // velocity of I in W, m/s
  core::Vec3 gyro_bias = core::Vec3::Zero();        // rad/s, in I
  core::Vec3 accel_bias = core::Vec3::Zero();       // m/s², in I
  core::Vec3 gravity = core::Vec3(0, 0, -9.80665);  // in W, m/s²
  double inv_exposure = 1.0;                        // camera inverse exposure (relative)
  // Camera calibration as a correction ΔT = (ΔR, Δt) of sensors.yaml's extrinsic, in the
  // camera frame: T_imu_camera = T_imu_camera(sensors.yaml) · ΔT. Identity: the nominal.
  core::SO3 camera_rot_correction;
  core::Vec3 camera_pos_correction = core::Vec3::Zero();  // m, camera frame
  // Added to the image stamp on top of sensors.yaml's camera_time_offset_ns to reach the
  // IMU clock, s.
  double camera_time_correction_s = 0;
  // LiDAR–IMU extrinsic as a correction ΔT = (ΔR, Δt) of sensors.yaml's, in I:
  // T_imu_lidar = ΔT · T_imu_lidar(sensors.yaml), so a point placed in I with the nominal
  // extrinsic is at ΔR·p + Δt. Identity: the nominal.
  core::SO3 lidar_rot_correction;
  core::Vec3 lidar_pos_correction = core::Vec3::Zero();  // m, I

  core::SE3 T_world_imu() const { return core::SE3(R_world_imu, p_world_imu); }
  core::SE3 lidar_correction() const {
    return core::SE3(lidar_rot_correction, lidar_pos_correction);
  }
  core::SE3 camera_correction() const {
    return core::SE3(camera_rot_correction, camera_pos_correction);
  }

  // x ⊞ δ with the layout above.
  NavState boxplus(const StateVec& delta) const;
  // The δ with other ⊞ δ = *this (rotation by Log(otherᵀ R)).
  StateVec boxminus(const NavState& other) const;
};

// The filter's belief: the state and its error covariance in the layout above.
struct Belief {
  NavState x;
  StateCov P = StateCov::Identity();
};

// Makes the block of N error components from `at` uncorrelated with the rest of the state,
// with covariance `block` (the calibration priors; a block-diagonal split keeps P positive).
template <int N>
void set_prior_block(int at, const Eigen::Matrix<double, N, N>& block, StateCov* P) {
  P->template middleRows<N>(at).setZero();
  P->template middleCols<N>(at).setZero();
  P->template block<N, N>(at, at) = block;
}

}  // namespace rmgs::frontend
