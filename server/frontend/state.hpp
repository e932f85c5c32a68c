// The IESKF state of the front-end (FAST-LIVO2's state): the IMU pose in the world,
// velocity, biases, gravity and the camera's inverse exposure time. Frames and units follow
// DESIGN.md §4: W is gravity aligned (z up), I the IMU body frame; SI units throughout.
#pragma once

#include <Eigen/Core>

#include "core/se3.hpp"
#include "core/so3.hpp"
#include "core/time.hpp"

namespace rmgs::frontend {

// Error-state layout: [δθ, δp, δv, δbg, δba, δg, δτ], 19 dimensions. The rotation error is
// on the right (R ⊞ δθ = R Exp(δθ)); the others are additive.
inline constexpr int kStateDim = 19;
inline constexpr int kRot = 0, kPos = 3, kVel = 6, kBg = 9, kBa = 12, kGrav = 15, kExpo = 18;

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

  core::SE3 T_world_imu() const { return core::SE3(R_world_imu, p_world_imu); }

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

}  // namespace rmgs::frontend
