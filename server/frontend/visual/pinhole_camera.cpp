#include "frontend/visual/pinhole_camera.hpp"

#include <stdexcept>

namespace rmgs::frontend {

PinholeCamera::PinholeCamera(const sensors::CameraIntrinsics& k, const core::SE3& T_imu_camera)
    : width_(static_cast<int>(k.width)),
      height_(static_cast<int>(k.height)),
      fx_(k.fx),
      fy_(k.fy),
      cx_(k.cx),
      cy_(k.cy),
      T_imu_camera_(T_imu_camera),
      T_camera_imu_(T_imu_camera.inverse()),
      nominal_T_imu_camera_(T_imu_camera),
      R_ci_(T_camera_imu_.rotation().matrix()) {
  if (!(fx_ > 0 && fy_ > 0) || width_ <= 0 || height_ <= 0)
    throw std::invalid_argument("PinholeCamera: need fx, fy > 0 and a positive image size");
}

core::SE3 PinholeCamera::T_camera_world(const NavState& x) const {
  return T_camera_imu_ * x.T_world_imu().inverse();
}

PinholeCamera PinholeCamera::corrected(const NavState& x) const {
  PinholeCamera c = *this;
  c.T_imu_camera_ = nominal_T_imu_camera_ * x.camera_correction();
  c.T_camera_imu_ = c.T_imu_camera_.inverse();
  c.R_ci_ = c.T_camera_imu_.rotation().matrix();
  c.R_correction_T_ = x.camera_rot_correction.matrix().transpose();
  return c;
}

Eigen::Matrix<double, 2, 3> PinholeCamera::projection_jacobian(const core::Vec3& p_c) const {
  const double iz = 1.0 / p_c.z();
  Eigen::Matrix<double, 2, 3> du_dpc;
  du_dpc << fx_ * iz, 0, -fx_ * p_c.x() * iz * iz,  //
      0, fy_ * iz, -fy_ * p_c.y() * iz * iz;
  return du_dpc;
}

Mat26 PinholeCamera::pose_jacobian(const core::Vec3& p_i, const core::Vec3& p_c,
                                   const core::Mat3& R_cw) const {
  const Eigen::Matrix<double, 2, 3> du_dpc = projection_jacobian(p_c);
  Mat26 J;
  J.leftCols<3>() = du_dpc * (R_ci_ * core::hat(p_i));
  J.rightCols<3>() = -du_dpc * R_cw;
  return J;
}

Mat27 PinholeCamera::calibration_jacobian(const core::Vec3& p_c, const Mat26& J_pose,
                                          const core::Vec3& omega_imu,
                                          const core::Vec3& v_world) const {
  const Eigen::Matrix<double, 2, 3> du_dpc = projection_jacobian(p_c);
  Mat27 J;
  J.leftCols<3>() = du_dpc * core::hat(p_c);
  J.middleCols<3>(3) = -du_dpc * R_correction_T_;
  J.col(6) = J_pose.leftCols<3>() * omega_imu + J_pose.rightCols<3>() * v_world;
  return J;
}

}  // namespace rmgs::frontend
