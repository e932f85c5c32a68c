// Template definitions for map/gaussians.hpp.
#pragma once

#include <stdexcept>
#include <string>

namespace rmgs::map {

template <class T>
void GaussiansT<T>::resize(std::size_t n) {
  means.resize(n, Vec3::Zero());
  log_scales.resize(n, Vec3::Zero());
  rotations.resize(n, Vec4(1, 0, 0, 0));
  opacity_logits.resize(n, T(0));
  sh.resize(n * sh_coeffs() * 3, T(0));
}

template <class T>
void GaussiansT<T>::push_back(const Vec3& mean, const Vec3& log_scale, const Vec4& rotation_wxyz,
                              T opacity_logit, const std::vector<T>& sh_values) {
  const std::size_t k = static_cast<std::size_t>(sh_coeffs()) * 3;
  if (!sh_values.empty() && sh_values.size() != k)
    throw std::invalid_argument("Gaussians::push_back: expected " + std::to_string(k) +
                                " SH values, got " + std::to_string(sh_values.size()));
  means.push_back(mean);
  log_scales.push_back(log_scale);
  rotations.push_back(rotation_wxyz);
  opacity_logits.push_back(opacity_logit);
  if (sh_values.empty())
    sh.resize(sh.size() + k, T(0));
  else
    sh.insert(sh.end(), sh_values.begin(), sh_values.end());
}

template <class T>
void GaussiansT<T>::append(const GaussiansT& o) {
  if (o.sh_degree != sh_degree)
    throw std::invalid_argument("Gaussians::append: SH degree " + std::to_string(o.sh_degree) +
                                " into a set of degree " + std::to_string(sh_degree));
  means.insert(means.end(), o.means.begin(), o.means.end());
  log_scales.insert(log_scales.end(), o.log_scales.begin(), o.log_scales.end());
  rotations.insert(rotations.end(), o.rotations.begin(), o.rotations.end());
  opacity_logits.insert(opacity_logits.end(), o.opacity_logits.begin(), o.opacity_logits.end());
  sh.insert(sh.end(), o.sh.begin(), o.sh.end());
}

template <class T>
void GaussiansT<T>::keep_if(const std::vector<std::uint8_t>& keep) {
  if (keep.size() != size())
    throw std::invalid_argument("Gaussians::keep_if: mask of " + std::to_string(keep.size()) +
                                " for " + std::to_string(size()) + " Gaussians");
  const std::size_t k = static_cast<std::size_t>(sh_coeffs()) * 3;
  std::size_t j = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (!keep[i]) continue;
    if (j != i) {
      means[j] = means[i];
      log_scales[j] = log_scales[i];
      rotations[j] = rotations[i];
      opacity_logits[j] = opacity_logits[i];
      std::copy(sh.begin() + i * k, sh.begin() + (i + 1) * k, sh.begin() + j * k);
    }
    ++j;
  }
  means.resize(j);
  log_scales.resize(j);
  rotations.resize(j);
  opacity_logits.resize(j);
  sh.resize(j * k);
}

template <class T>
void GaussiansT<T>::check_consistent() const {
  const std::size_t n = size();
  const auto check = [&](std::size_t got, std::size_t want, const char* what) {
    if (got != want)
      throw std::invalid_argument(std::string("Gaussians: ") + what + " has " +
                                  std::to_string(got) + " entries, expected " +
                                  std::to_string(want));
  };
  if (sh_degree < 0 || sh_degree > kMaxShDegree)
    throw std::invalid_argument("Gaussians: SH degree " + std::to_string(sh_degree) +
                                " is not in 0..3");
  check(log_scales.size(), n, "log_scales");
  check(rotations.size(), n, "rotations");
  check(opacity_logits.size(), n, "opacity_logits");
  check(sh.size(), n * sh_coeffs() * 3, "sh");
}

template <class T>
template <class U>
GaussiansT<U> GaussiansT<T>::cast() const {
  GaussiansT<U> o(sh_degree);
  o.means.reserve(size());
  for (const auto& v : means)
    o.means.push_back(v.template cast<U>());
  for (const auto& v : log_scales)
    o.log_scales.push_back(v.template cast<U>());
  for (const auto& v : rotations)
    o.rotations.push_back(v.template cast<U>());
  for (T v : opacity_logits)
    o.opacity_logits.push_back(static_cast<U>(v));
  for (T v : sh)
    o.sh.push_back(static_cast<U>(v));
  return o;
}

}  // namespace rmgs::map
