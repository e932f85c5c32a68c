// The CUDA sparse Adam step against the CPU's (render/sparse_adam.hpp) over several steps
// with changing update masks: parameters, moments and per-Gaussian step counters, and the
// skipping and counting of Gaussians whose gradient holds a NaN or an infinity.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "cuda/device_gaussians_io.hpp"
#include "cuda/sparse_adam.hpp"
#include "cuda_test_util.hpp"
#include "render/sparse_adam.hpp"

namespace rmgs::cuda::test {
namespace {

map::Gaussians random_gaussians(std::size_t n, int degree, float spread, std::mt19937& rng) {
  std::normal_distribution<float> N(0.f, spread);
  map::Gaussians g(degree);
  g.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    g.means[i] = {N(rng), N(rng), N(rng)};
    g.log_scales[i] = {N(rng), N(rng), N(rng)};
    g.rotations[i] = {N(rng), N(rng), N(rng), N(rng)};
    g.opacity_logits[i] = N(rng);
  }
  for (auto& v : g.sh)
    v = N(rng);
  return g;
}

void upload(const map::Gaussians& g, DeviceGaussians& d) {
  d = DeviceGaussians{};
  d.sh_degree = g.sh_degree;
  d.resize(g.size(), false);
  upload_at(d, 0, g);
}

map::Gaussians download(const DeviceGaussians& d) {
  map::Gaussians g;
  cuda::download(d, g);
  return g;
}

// Relative to the values' scale: the two sides differ by float rounding only.
void expect_close(const map::Gaussians& a, const map::Gaussians& b, const std::string& what) {
  EXPECT_LT(rel_err(a.means, b.means), 1e-6) << what << " means";
  EXPECT_LT(rel_err(a.log_scales, b.log_scales), 1e-6) << what << " log_scales";
  EXPECT_LT(rel_err(a.rotations, b.rotations), 1e-6) << what << " rotations";
  EXPECT_LT(rel_err(a.opacity_logits, b.opacity_logits), 1e-6) << what << " opacity";
  EXPECT_LT(rel_err(a.sh, b.sh), 1e-6) << what << " sh";
}

TEST(CudaSparseAdam, StepsMatchTheCpuAndSkipNonFiniteGradients) {
  RMGS_REQUIRE_GPU();
  const std::size_t n = 700;
  const int degree = 1;
  std::mt19937 rng(17);
  map::Gaussians cpu_params = random_gaussians(n, degree, 1.f, rng);
  render::AdamConfig A;
  render::SparseAdam cpu_adam(A, degree, n);
  DeviceGaussians params;
  upload(cpu_params, params);
  AdamDeviceState state;
  for (DeviceGaussians* s : {&state.m, &state.v}) {
    s->sh_degree = degree;
    s->resize(n, false);
    s->zero();
  }
  state.steps.resize(n);
  state.steps.zero();
  const AdamHyper hyper{A.lr_means,   A.lr_log_scales, A.lr_rotations, A.lr_opacity, A.lr_sh_dc,
                        A.lr_sh_rest, A.beta1,         A.beta2,        A.eps};
  const float nan = std::numeric_limits<float>::quiet_NaN(),
              inf = std::numeric_limits<float>::infinity();
  for (int step = 0; step < 4; ++step) {
    const std::string what = "step " + std::to_string(step);
    map::Gaussians grads = random_gaussians(n, degree, 0.1f * float(step + 1), rng);
    std::vector<std::uint8_t> update(n);
    for (auto& u : update)
      u = rng() % 3 != 0;  // a third sits out each step: lazy moments, own step counts
    update[5] = update[9] = update[11] = 1;
    if (step == 1) {
      grads.opacity_logits[5] = nan;
      grads.sh[9 * 12 + 7] = -inf;
      grads.rotations[11].w() = inf;
    }
    DeviceGaussians g_dev;
    upload(grads, g_dev);
    DeviceBuffer<std::uint8_t> update_dev;
    update_dev.upload(update);
    const render::AdamStepStats c = cpu_adam.step(cpu_params, grads, update);
    const AdamCounts d = sparse_adam_step(params, g_dev, update_dev.data(), state, hyper);
    EXPECT_EQ(d.updated, c.updated) << what;
    EXPECT_EQ(d.skipped_nonfinite, c.skipped_nonfinite) << what;
    if (step == 1) {
      EXPECT_EQ(c.skipped_nonfinite, 3u);
    }
    expect_close(download(params), cpu_params, what + " parameters");
    expect_close(download(state.m), cpu_adam.first_moments(), what + " first moments");
    expect_close(download(state.v), cpu_adam.second_moments(), what + " second moments");
    EXPECT_EQ(state.steps.to_host(), cpu_adam.steps()) << what << " step counts";
  }
}

}  // namespace
}  // namespace rmgs::cuda::test
