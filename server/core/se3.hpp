// Rigid transforms T_a_b (maps points from frame b to frame a: p_a = R p_b + t).
// Tangent vectors are ξ = [ρ; φ] (translation part first, metres; rotation part, radians)
// and perturbations are on the right: T ⊞ ξ = T · Exp(ξ), T1 ⊟ T2 = Log(T2⁻¹ T1).
#pragma once

#include <Eigen/Core>

#include "core/so3.hpp"

namespace rmgs::core {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

class SE3 {
 public:
  SE3() : t_(Vec3::Zero()) {}
  SE3(const SO3& R, const Vec3& t) : R_(R), t_(t) {}
  // The rotation block is projected to SO(3); the bottom row is not checked.
  static SE3 from_matrix(const Mat4& T);
  static SE3 exp(const Vec6& xi);

  Vec6 log() const;
  Mat4 matrix() const;
  const SO3& rotation() const { return R_; }
  const Vec3& translation() const { return t_; }
  SE3 inverse() const;

  SE3 operator*(const SE3& o) const { return SE3(R_ * o.R_, R_ * o.t_ + t_); }
  Vec3 operator*(const Vec3& p) const { return R_ * p + t_; }

  SE3 boxplus(const Vec6& xi) const { return *this * exp(xi); }
  Vec6 boxminus(const SE3& other) const { return (other.inverse() * *this).log(); }

  // Adjoint: T Exp(ξ) T⁻¹ = Exp(Ad(T) ξ), for ξ = [ρ; φ].
  Mat6 adjoint() const;

 private:
  SO3 R_;
  Vec3 t_;
};

}  // namespace rmgs::core
