// Rotations: SO(3) exponential and logarithm maps and their Jacobians on Eigen types.
// Perturbations are on the right: R ⊞ δ = R · Exp(δ), R1 ⊟ R2 = Log(R2ᵀ R1), δ in radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace rmgs::core {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// The skew-symmetric matrix with hat(a) * b = a × b.
Mat3 hat(const Vec3& v);

class SO3 {
 public:
  SO3() : q_(Quat::Identity()) {}
  // Normalizes q.
  explicit SO3(const Quat& q) : q_(q.normalized()) {}
  // Projects a (nearly) orthonormal matrix to the closest rotation.
  static SO3 from_matrix(const Mat3& R);
  // Exp: rotation vector (axis * angle, radians) to rotation.
  static SO3 exp(const Vec3& phi);
  // From w, x, y, z, the order of every file and wire format (DESIGN.md §4). Normalizes.
  static SO3 from_wxyz(double w, double x, double y, double z);
  static SO3 from_wxyz(const std::array<double, 4>& wxyz);

  // Log: the rotation vector with angle in [0, π].
  Vec3 log() const;
  std::array<double, 4> wxyz() const;
  const Quat& quaternion() const { return q_; }
  Mat3 matrix() const { return q_.toRotationMatrix(); }
  SO3 inverse() const { return SO3(q_.conjugate()); }

  SO3 operator*(const SO3& o) const { return SO3(q_ * o.q_); }
  Vec3 operator*(const Vec3& p) const { return q_ * p; }

  SO3 boxplus(const Vec3& delta) const { return *this * exp(delta); }
  Vec3 boxminus(const SO3& other) const { return (other.inverse() * *this).log(); }

 private:
  Quat q_;
};

// Right Jacobian Jr(φ): Exp(φ + δ) ≈ Exp(φ) Exp(Jr(φ) δ).
Mat3 so3_right_jacobian(const Vec3& phi);
Mat3 so3_right_jacobian_inverse(const Vec3& phi);
// Left Jacobian Jl(φ) = Jr(-φ).
Mat3 so3_left_jacobian(const Vec3& phi);
Mat3 so3_left_jacobian_inverse(const Vec3& phi);

}  // namespace rmgs::core
