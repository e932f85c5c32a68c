// Sparse Adam with per-Gaussian bias correction (sparse_adam.hpp).
#include "render/sparse_adam.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rmgs::render {

namespace {

// Zero state for Gaussians [from, size): GaussiansT::resize gives new rotations the
// identity (1, 0, 0, 0), which is right for parameters but not for moments.
void zero_from(map::GaussiansT<float>& g, std::size_t from) {
  const std::size_t k = std::size_t(g.sh_coeffs()) * 3;
  for (std::size_t i = from; i < g.size(); ++i) {
    g.means[i].setZero();
    g.log_scales[i].setZero();
    g.rotations[i].setZero();
    g.opacity_logits[i] = 0.f;
    std::fill(g.sh.begin() + i * k, g.sh.begin() + (i + 1) * k, 0.f);
  }
}

void check_size(const char* what, std::size_t got, std::size_t want) {
  if (got != want)
    throw std::invalid_argument(std::string("SparseAdam: ") + what + " has " + std::to_string(got) +
                                " Gaussians, state has " + std::to_string(want));
}

bool all_finite(const float* g, std::size_t n) {
  for (std::size_t j = 0; j < n; ++j)
    if (!std::isfinite(g[j])) return false;
  return true;
}

}  // namespace

SparseAdam::SparseAdam(const AdamConfig& config, int sh_degree, std::size_t n)
    : config_(config), m_(sh_degree), v_(sh_degree) {
  append(n);
}

void SparseAdam::append(std::size_t n) {
  const std::size_t old = size();
  m_.resize(old + n);
  v_.resize(old + n);
  zero_from(m_, old);
  zero_from(v_, old);
  steps_.resize(old + n, 0);
}

void SparseAdam::keep_if(const std::vector<std::uint8_t>& keep) {
  check_size("keep_if mask", keep.size(), size());
  m_.keep_if(keep);
  v_.keep_if(keep);
  std::size_t j = 0;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) steps_[j++] = steps_[i];
  steps_.resize(j);
}

void SparseAdam::reset(const std::vector<std::uint8_t>& which) {
  check_size("reset mask", which.size(), size());
  const std::size_t k = std::size_t(m_.sh_coeffs()) * 3;
  for (std::size_t i = 0; i < which.size(); ++i) {
    if (!which[i]) continue;
    for (auto* g : {&m_, &v_}) {
      g->means[i].setZero();
      g->log_scales[i].setZero();
      g->rotations[i].setZero();
      g->opacity_logits[i] = 0.f;
      std::fill(g->sh.begin() + i * k, g->sh.begin() + (i + 1) * k, 0.f);
    }
    steps_[i] = 0;
  }
}

AdamStepStats SparseAdam::step(map::GaussiansT<float>& params, const map::GaussiansT<float>& grads,
                               const std::vector<std::uint8_t>& update) {
  check_size("params", params.size(), size());
  check_size("grads", grads.size(), size());
  check_size("update mask", update.size(), size());
  params.check_consistent();
  grads.check_consistent();
  if (params.sh_degree != sh_degree() || grads.sh_degree != sh_degree())
    throw std::invalid_argument(
        "SparseAdam: SH degree of params " + std::to_string(params.sh_degree) + " / grads " +
        std::to_string(grads.sh_degree) + ", state " + std::to_string(sh_degree()));
  ++total_steps_;
  const AdamConfig c = config_;
  const std::size_t k = std::size_t(m_.sh_coeffs()) * 3;

  const auto body = [&](const tbb::blocked_range<std::size_t>& r, AdamStepStats s) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      if (!update[i]) continue;
      const float* gsh = grads.sh_of(i);
      if (!grads.means[i].allFinite() || !grads.log_scales[i].allFinite() ||
          !grads.rotations[i].allFinite() || !std::isfinite(grads.opacity_logits[i]) ||
          !all_finite(gsh, k)) {
        ++s.skipped_nonfinite;
        continue;
      }
      const std::uint32_t t = ++steps_[i];
      // Double for the powers: β2^t for small t is 1 − small, where float loses digits.
      const double bc1 = 1.0 - std::pow(double(c.beta1), double(t));
      const double bc2 = 1.0 - std::pow(double(c.beta2), double(t));
      const float step1 = float(1.0 / bc1), inv_sqrt_bc2 = float(1.0 / std::sqrt(bc2));
      const auto adam = [&](float& p, float& m, float& v, float g, float lr) {
        m = c.beta1 * m + (1.f - c.beta1) * g;
        v = c.beta2 * v + (1.f - c.beta2) * g * g;
        p -= lr * (m * step1) / (std::sqrt(v) * inv_sqrt_bc2 + c.eps);
      };
      for (int d = 0; d < 3; ++d) {
        adam(params.means[i][d], m_.means[i][d], v_.means[i][d], grads.means[i][d], c.lr_means);
        adam(params.log_scales[i][d], m_.log_scales[i][d], v_.log_scales[i][d],
             grads.log_scales[i][d], c.lr_log_scales);
      }
      for (int d = 0; d < 4; ++d)
        adam(params.rotations[i][d], m_.rotations[i][d], v_.rotations[i][d], grads.rotations[i][d],
             c.lr_rotations);
      adam(params.opacity_logits[i], m_.opacity_logits[i], v_.opacity_logits[i],
           grads.opacity_logits[i], c.lr_opacity);
      float* p = params.sh_of(i);
      float* m = m_.sh_of(i);
      float* v = v_.sh_of(i);
      for (std::size_t j = 0; j < k; ++j)  // j < 3: the DC term (k = 0), channels RGB
        adam(p[j], m[j], v[j], gsh[j], j < 3 ? c.lr_sh_dc : c.lr_sh_rest);
      ++s.updated;
    }
    return s;
  };
  return tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, size(), 1024), AdamStepStats{},
                              body, [](AdamStepStats a, const AdamStepStats& b) {
                                a.updated += b.updated;
                                a.skipped_nonfinite += b.skipped_nonfinite;
                                return a;
                              });
}

}  // namespace rmgs::render
