// How far apart two rotations or two directions are (radians, in [0, π]), by atan2 of the
// sine and cosine parts: exact to rounding at every angle. acos of a trace or of a dot
// product resolves nothing below ~1e-8 rad, and with inputs that are not exactly unit or
// orthonormal (a matrix printed to 6 digits, a float quaternion) its argument passes 1, so
// a clamp turns errors up to a tenth of a degree into 0. For tests and evaluations that
// bound an error.
#pragma once

#include <cmath>

#include "core/so3.hpp"

namespace rmgs::core {

// The angle of a⁻¹ b (SO3 normalizes its quaternion; log is 2 atan2(|v|, |w|)).
inline double angle_between(const SO3& a, const SO3& b) {
  return (a.inverse() * b).log().norm();
}

// The angle between u and v, of any non-zero lengths.
inline double angle_between(const Vec3& u, const Vec3& v) {
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

// A Gaussian's rotation (w, x, y, z, float, of any norm and sign) as an SO3.
inline SO3 so3_from_wxyz(const Eigen::Vector4f& q) {
  return SO3::from_wxyz(q[0], q[1], q[2], q[3]);
}

}  // namespace rmgs::core
