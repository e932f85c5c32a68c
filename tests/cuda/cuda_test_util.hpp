// Shared by the CUDA tests (not a test source: the glob takes test_*.cpp only): the GPU
// skip, backend construction, random scenes (tests/render's generator) and error measures.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../render/test_rasterizer_scenes.hpp"
#include "cuda/device_query.hpp"
#include "render/backend.hpp"

namespace rmgs::cuda::test {

// Empty when the CUDA backend can run here, else why not.
inline std::string gpu_missing() {
  const std::string why = unusable_reason();
  return why.empty() ? "" : "no usable GPU: " + why;
}

// First statement of every test that needs a GPU.
#define RMGS_REQUIRE_GPU()                                           \
  do {                                                               \
    const std::string rmgs_why_ = ::rmgs::cuda::test::gpu_missing(); \
    if (!rmgs_why_.empty()) GTEST_SKIP() << rmgs_why_;               \
  } while (0)

inline std::unique_ptr<render::Backend> make(const std::string& kind,
                                             render::BackendConfig cfg = {}) {
  cfg.kind = kind;
  auto b = render::make_backend(cfg);
  EXPECT_EQ(b->name(), kind);
  return b;
}

inline map::Gaussians scene(const render::Camera& cam, int n, int sh_degree, unsigned seed) {
  render::test::SceneParams sp;
  sp.n = n;
  sp.sh_degree = sh_degree;
  return render::test::random_scene(cam, sp, seed).cast<float>();
}

// A random loss gradient on every image of a w x h render: U(-1, 1) on RGB, 0.3 U on
// depth, 0.5 U on alpha.
inline render::ImageGrads random_image_grads(int w, int h, unsigned seed) {
  const std::size_t npix = std::size_t(w) * h;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(-1.f, 1.f);
  render::ImageGrads dL;
  dL.rgb.resize(3 * npix);
  dL.depth.resize(npix);
  dL.alpha.resize(npix);
  for (auto& v : dL.rgb)
    v = U(rng);
  for (auto& v : dL.depth)
    v = 0.3f * U(rng);
  for (auto& v : dL.alpha)
    v = 0.5f * U(rng);
  return dL;
}

inline double mean_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  if (a.empty() || a.size() != b.size()) return a.size() == b.size() ? 0.0 : 1e30;
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    s += std::abs(double(a[i]) - double(b[i]));
  return s / double(a.size());
}

// ‖a − b‖ / ‖b‖ over flat float arrays (b the reference); 0 when both are zero.
inline double rel_err(const float* a, const float* b, std::size_t n) {
  double d = 0, r = 0;
  for (std::size_t i = 0; i < n; ++i) {
    d += (double(a[i]) - double(b[i])) * (double(a[i]) - double(b[i]));
    r += double(b[i]) * double(b[i]);
  }
  if (r == 0) return d == 0 ? 0.0 : 1e30;
  return std::sqrt(d / r);
}
template <class V>
double rel_err(const std::vector<V>& a, const std::vector<V>& b) {
  EXPECT_EQ(a.size(), b.size());
  if (a.size() != b.size()) return 1e30;
  constexpr std::size_t k = sizeof(V) / sizeof(float);
  return rel_err(reinterpret_cast<const float*>(a.data()), reinterpret_cast<const float*>(b.data()),
                 a.size() * k);
}

}  // namespace rmgs::cuda::test
