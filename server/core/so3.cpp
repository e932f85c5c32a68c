#include "core/so3.hpp"

#include <cmath>

namespace rmgs::core {
namespace {
// Below this angle the series expansions are used; their error is O(θ⁴) ≈ 1e-16 here.
constexpr double kSmallAngle = 1e-4;
}  // namespace

Mat3 hat(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

SO3 SO3::from_matrix(const Mat3& R) {
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 Rn = svd.matrixU() * svd.matrixV().transpose();
  if (Rn.determinant() < 0) {
    Mat3 U = svd.matrixU();
    U.col(2) *= -1;
    Rn = U * svd.matrixV().transpose();
  }
  return SO3(Quat(Rn));
}

SO3 SO3::exp(const Vec3& phi) {
  const double theta = phi.norm();
  if (theta < kSmallAngle) {
    // q ≈ [1 - θ²/8, φ/2 (1 - θ²/24)]
    const double t2 = theta * theta;
    Vec3 v = 0.5 * (1.0 - t2 / 24.0) * phi;
    return SO3(Quat(1.0 - t2 / 8.0, v.x(), v.y(), v.z()));
  }
  const double half = 0.5 * theta;
  Vec3 v = std::sin(half) / theta * phi;
  return SO3(Quat(std::cos(half), v.x(), v.y(), v.z()));
}

SO3 SO3::from_wxyz(double w, double x, double y, double z) {
  return SO3(Quat(w, x, y, z));
}

SO3 SO3::from_wxyz(const std::array<double, 4>& q) {
  return from_wxyz(q[0], q[1], q[2], q[3]);
}

Vec3 SO3::log() const {
  // q and -q are the same rotation; w >= 0 gives the angle in [0, π].
  Quat q = q_.w() < 0 ? Quat(-q_.w(), -q_.x(), -q_.y(), -q_.z()) : q_;
  const Vec3 v(q.x(), q.y(), q.z());
  const double s = v.norm();
  if (s < 0.5 * kSmallAngle) {
    // θ ≈ 2s, φ ≈ 2 v / w (1 - s²/(3w²))
    return (2.0 / q.w()) * (1.0 - s * s / (3.0 * q.w() * q.w())) * v;
  }
  const double theta = 2.0 * std::atan2(s, q.w());
  return theta / s * v;
}

std::array<double, 4> SO3::wxyz() const {
  return {q_.w(), q_.x(), q_.y(), q_.z()};
}

Mat3 so3_right_jacobian(const Vec3& phi) {
  const double theta = phi.norm();
  const Mat3 W = hat(phi);
  if (theta < kSmallAngle) return Mat3::Identity() - 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Mat3::Identity() - (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Mat3 so3_right_jacobian_inverse(const Vec3& phi) {
  const double theta = phi.norm();
  const Mat3 W = hat(phi);
  if (theta < kSmallAngle) return Mat3::Identity() + 0.5 * W + W * W / 12.0;
  const double t2 = theta * theta;
  const double c = 1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Mat3::Identity() + 0.5 * W + c * W * W;
}

Mat3 so3_left_jacobian(const Vec3& phi) {
  return so3_right_jacobian(-phi);
}

Mat3 so3_left_jacobian_inverse(const Vec3& phi) {
  return so3_right_jacobian_inverse(-phi);
}

}  // namespace rmgs::core
