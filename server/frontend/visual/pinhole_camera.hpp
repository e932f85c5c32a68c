// The undistorted pinhole camera of the visual update and its projection Jacobians. Camera
// frame C is OpenCV's (x right, y down, z forward); pixel centres at integer coordinates.
// A world point maps to C by T_camera_world = (T_world_imu · T_imu_camera)⁻¹. The extrinsic
// given at construction is sensors.yaml's (the nominal); corrected(x) is the camera with the
// state's online calibration applied (state.hpp, camera_calibration.hpp).
#pragma once

#include <Eigen/Core>

#include "core/se3.hpp"
#include "frontend/state.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::frontend {

using Mat26 = Eigen::Matrix<double, 2, 6>;
using Mat27 = Eigen::Matrix<double, 2, kCamDim>;

class PinholeCamera {
 public:
  PinholeCamera() = default;
  // K = (fx, fy, cx, cy) and the image size of `intrinsics` (distortion ignored: images are
  // undistorted beforehand). Throws std::invalid_argument unless fx, fy > 0 and the size is
  // positive.
  PinholeCamera(const sensors::CameraIntrinsics& intrinsics, const core::SE3& T_imu_camera);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  const core::SE3& T_imu_camera() const { return T_imu_camera_; }
  const core::SE3& T_camera_imu() const { return T_camera_imu_; }
  // The same camera with T_imu_camera = nominal · x.camera_correction() (the nominal is kept:
  // correcting a corrected camera starts from the nominal again).
  PinholeCamera corrected(const NavState& x) const;

  // T_camera_world for the IMU pose of x.
  core::SE3 T_camera_world(const NavState& x) const;

  // Level-0 pixel of a camera point; requires p_c.z() > 0.
  Eigen::Vector2d project(const core::Vec3& p_c) const {
    return {fx_ * p_c.x() / p_c.z() + cx_, fy_ * p_c.y() / p_c.z() + cy_};
  }
  // The camera point at depth z (camera z) seen at level-0 pixel u.
  core::Vec3 unproject(const Eigen::Vector2d& u, double z) const {
    return {z * (u.x() - cx_) / fx_, z * (u.y() - cy_) / fy_, z};
  }
  bool in_image(const Eigen::Vector2d& u) const {
    return u.x() >= 0 && u.y() >= 0 && u.x() <= width_ - 1 && u.y() <= height_ - 1;
  }

  // ∂u/∂p_c of a camera point (level-0 px per m); requires p_c.z() > 0.
  Eigen::Matrix<double, 2, 3> projection_jacobian(const core::Vec3& p_c) const;

  // ∂u/∂[δθ, δp] (level-0 pixels per rad and per m) of the pixel of world point p_w at IMU
  // pose (R_wi, p_wi), with the right perturbation R_wi·Exp(δθ), p_wi + δp:
  // p_i = R_wiᵀ(p_w − p_wi), ∂p_i/∂δθ = [p_i]×, ∂p_i/∂δp = −R_wiᵀ, p_c = R_ci p_i + t_ci.
  // `p_i` and `p_c` are the point in I and C; `R_cw` = R_ci R_wiᵀ.
  Mat26 pose_jacobian(const core::Vec3& p_i, const core::Vec3& p_c, const core::Mat3& R_cw) const;

  // ∂u/∂[δφc, δtc, δdt] of the same pixel for the calibration correction ΔT = (ΔR, Δt) of
  // this camera (T_imu_camera = nominal · ΔT, ΔR ⊞ δφc, Δt + δtc): p_c = ΔRᵀ(p_c,nominal − Δt),
  // so ∂p_c/∂δφc = [p_c]×, ∂p_c/∂δtc = −ΔRᵀ. A time-offset change δdt moves the image along
  // the motion: R_wi·Exp(ω δdt), p_wi + v δdt, so its column is J_pose·[ω; v]. `J_pose` is
  // pose_jacobian() of the pixel, ω the bias-corrected rate (I, rad/s), v the velocity (W).
  Mat27 calibration_jacobian(const core::Vec3& p_c, const Mat26& J_pose,
                             const core::Vec3& omega_imu, const core::Vec3& v_world) const;

 private:
  int width_ = 0, height_ = 0;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  core::SE3 T_imu_camera_, T_camera_imu_;
  core::SE3 nominal_T_imu_camera_;
  core::Mat3 R_ci_ = core::Mat3::Identity();
  core::Mat3 R_correction_T_ = core::Mat3::Identity();  // ΔRᵀ
};

}  // namespace rmgs::frontend
