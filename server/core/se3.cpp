#include "core/se3.hpp"

namespace rmgs::core {

SE3 SE3::from_matrix(const Mat4& T) {
  return SE3(SO3::from_matrix(T.topLeftCorner<3, 3>()), T.topRightCorner<3, 1>());
}

SE3 SE3::exp(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return SE3(SO3::exp(phi), so3_left_jacobian(phi) * rho);
}

Vec6 SE3::log() const {
  const Vec3 phi = R_.log();
  Vec6 xi;
  xi.head<3>() = so3_left_jacobian_inverse(phi) * t_;
  xi.tail<3>() = phi;
  return xi;
}

Mat4 SE3::matrix() const {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = R_.matrix();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

SE3 SE3::inverse() const {
  const SO3 Ri = R_.inverse();
  return SE3(Ri, -(Ri * t_));
}

Mat6 SE3::adjoint() const {
  const Mat3 R = R_.matrix();
  Mat6 A = Mat6::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = hat(t_) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

}  // namespace rmgs::core
