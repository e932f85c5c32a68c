// Real spherical harmonics up to degree 3 with the constants and sign conventions of the
// INRIA 3DGS code (so coefficients from its PLY files render the same colours).
#pragma once

#include <Eigen/Core>

#include "map/gaussians.hpp"

namespace rmgs::render::cpu {

namespace sh_const {
constexpr double C0 = map::kShC0;
constexpr double C1 = 0.4886025119029199;
constexpr double C2[5] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005,
                          -1.0925484305920792, 0.5462742152960396};
constexpr double C3[7] = {-0.5900435899266435, 2.890611442640554,   -0.4570457994644658,
                          0.3731763325901154,  -0.4570457994644658, 1.445305721320277,
                          -0.5900435899266435};
}  // namespace sh_const

// Basis values Y_k(d) for k < (degree + 1)², d a unit direction. When `grad` is non-null it
// also receives dY_k/dd (3 per k, as if d were unconstrained).
template <class T>
inline void sh_basis(int degree, const Eigen::Matrix<T, 3, 1>& d, T* Y, T* grad = nullptr) {
  using namespace sh_const;
  const T x = d.x(), y = d.y(), z = d.z();
  const auto set = [&](int k, double c, T v, T gx, T gy, T gz) {
    Y[k] = T(c) * v;
    if (grad) {
      grad[3 * k] = T(c) * gx;
      grad[3 * k + 1] = T(c) * gy;
      grad[3 * k + 2] = T(c) * gz;
    }
  };
  set(0, C0, T(1), T(0), T(0), T(0));
  if (degree < 1) return;
  set(1, -C1, y, T(0), T(1), T(0));
  set(2, C1, z, T(0), T(0), T(1));
  set(3, -C1, x, T(1), T(0), T(0));
  if (degree < 2) return;
  const T xx = x * x, yy = y * y, zz = z * z;
  set(4, C2[0], x * y, y, x, T(0));
  set(5, C2[1], y * z, T(0), z, y);
  set(6, C2[2], T(2) * zz - xx - yy, T(-2) * x, T(-2) * y, T(4) * z);
  set(7, C2[3], x * z, z, T(0), x);
  set(8, C2[4], xx - yy, T(2) * x, T(-2) * y, T(0));
  if (degree < 3) return;
  set(9, C3[0], y * (T(3) * xx - yy), T(6) * x * y, T(3) * (xx - yy), T(0));
  set(10, C3[1], x * y * z, y * z, x * z, x * y);
  set(11, C3[2], y * (T(4) * zz - xx - yy), T(-2) * x * y, T(4) * zz - xx - T(3) * yy,
      T(8) * y * z);
  set(12, C3[3], z * (T(2) * zz - T(3) * xx - T(3) * yy), T(-6) * x * z, T(-6) * y * z,
      T(6) * zz - T(3) * xx - T(3) * yy);
  set(13, C3[4], x * (T(4) * zz - xx - yy), T(4) * zz - T(3) * xx - yy, T(-2) * x * y,
      T(8) * x * z);
  set(14, C3[5], z * (xx - yy), T(2) * x * z, T(-2) * y * z, xx - yy);
  set(15, C3[6], x * (xx - T(3) * yy), T(3) * (xx - yy), T(-6) * x * y, T(0));
}

}  // namespace rmgs::render::cpu
