// A set of 3D Gaussians as a structure of arrays (DESIGN.md §4), in the world frame.
//
// Parameters are stored pre-activation, as in the INRIA 3DGS PLY:
//   mean (metres), log-scale (scale = exp), rotation quaternion w,x,y,z (normalized when
//   used), opacity logit (opacity = sigmoid), spherical-harmonics coefficients.
// SH layout in memory: coefficient-major with the colour channel innermost,
//   sh[(i * sh_coeffs() + k) * 3 + c]   for Gaussian i, coefficient k, channel c (RGB);
// k = 0 is the DC term; colour = SH(view direction) + 0.5, clamped at 0. (The PLY's
// f_rest_* order is channel-major; storage converts at that edge.)
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace rmgs::map {

// Coefficients per colour channel for an SH degree: (degree + 1)².
constexpr int sh_coeffs_for_degree(int degree) {
  return (degree + 1) * (degree + 1);
}
constexpr int kMaxShDegree = 3;
// The degree-0 SH basis constant (INRIA 3DGS): colour = kShC0 · DC + 0.5, so the DC term of
// a colour c ∈ [0, 1] is (c − 0.5) / kShC0.
constexpr double kShC0 = 0.28209479177387814;

template <class T>
struct GaussiansT {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Vec4 = Eigen::Matrix<T, 4, 1>;

  int sh_degree = 0;  // 0..3
  std::vector<Vec3> means;
  std::vector<Vec3> log_scales;
  std::vector<Vec4> rotations;  // w, x, y, z
  std::vector<T> opacity_logits;
  std::vector<T> sh;  // size() * sh_coeffs() * 3

  explicit GaussiansT(int degree = 0) : sh_degree(degree) {}

  std::size_t size() const { return means.size(); }
  int sh_coeffs() const { return sh_coeffs_for_degree(sh_degree); }
  // Resizes every array; new Gaussians are zero with identity rotation.
  void resize(std::size_t n);
  // Appends one Gaussian; `sh_values` holds sh_coeffs() * 3 values (or is empty: zeros).
  void push_back(const Vec3& mean, const Vec3& log_scale, const Vec4& rotation_wxyz,
                 T opacity_logit, const std::vector<T>& sh_values = {});
  // Appends all of `other` (same SH degree, else std::invalid_argument).
  void append(const GaussiansT& other);
  // Keeps the Gaussians whose keep[i] is non-zero (keep.size() == size()).
  void keep_if(const std::vector<std::uint8_t>& keep);
  // Throws std::invalid_argument naming the array whose length does not match.
  void check_consistent() const;

  T* sh_of(std::size_t i) { return sh.data() + i * sh_coeffs() * 3; }
  const T* sh_of(std::size_t i) const { return sh.data() + i * sh_coeffs() * 3; }

  // Converts the scalar type (float maps, double for gradient checks).
  template <class U>
  GaussiansT<U> cast() const;
};

using Gaussians = GaussiansT<float>;

}  // namespace rmgs::map

#include "map/gaussians_impl.hpp"
