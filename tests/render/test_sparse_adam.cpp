// Sparse Adam: a hand-computed two-step update, per-attribute rates, untouched Gaussians,
// per-Gaussian bias correction, state alignment through keep_if / append, NaN skipping.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "render/sparse_adam.hpp"

namespace rmgs::render {
namespace {

using map::Gaussians;

Gaussians make_params(std::size_t n, int degree = 0) {
  Gaussians g(degree);
  g.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    g.means[i] = Gaussians::Vec3(float(i), 1.f, 2.f);
    g.log_scales[i] = Gaussians::Vec3(-1.f, -2.f, -3.f);
    g.opacity_logits[i] = 0.3f * float(i);
    for (int k = 0; k < g.sh_coeffs() * 3; ++k)
      g.sh_of(i)[k] = 0.01f * float(k + i);
  }
  return g;
}

Gaussians zero_grads(std::size_t n, int degree = 0) {
  Gaussians g(degree);
  g.resize(n);
  for (auto& q : g.rotations)
    q.setZero();
  return g;
}

TEST(SparseAdam, DefaultsFrom3dgs) {
  const AdamConfig c;
  EXPECT_FLOAT_EQ(c.lr_means, 1.6e-4f);
  EXPECT_FLOAT_EQ(c.lr_log_scales, 5e-3f);
  EXPECT_FLOAT_EQ(c.lr_rotations, 1e-3f);
  EXPECT_FLOAT_EQ(c.lr_opacity, 5e-2f);
  EXPECT_FLOAT_EQ(c.lr_sh_dc, 2.5e-3f);
  EXPECT_FLOAT_EQ(c.lr_sh_rest, 1.25e-4f);
  EXPECT_FLOAT_EQ(c.beta1, 0.9f);
  EXPECT_FLOAT_EQ(c.beta2, 0.999f);
  EXPECT_FLOAT_EQ(c.eps, 1e-15f);
}

TEST(SparseAdam, HandComputedTwoSteps) {
  SparseAdam adam({}, 0, 1);
  auto p = make_params(1);
  const float p0 = p.opacity_logits[0];
  auto g = zero_grads(1);
  const std::vector<std::uint8_t> all{1};
  g.opacity_logits[0] = 0.5f;
  adam.step(p, g, all);
  // t = 1: m = 0.05, v = 0.00025, m̂ = 0.5, v̂ = 0.25: step = lr · 0.5 / 0.5 = lr.
  EXPECT_NEAR(p.opacity_logits[0], p0 - 0.05f, 1e-7);
  EXPECT_NEAR(adam.first_moments().opacity_logits[0], 0.05f, 1e-7);  // float: 1 − β is inexact
  EXPECT_NEAR(adam.second_moments().opacity_logits[0], 0.00025f, 1e-8);
  g.opacity_logits[0] = -0.2f;
  adam.step(p, g, all);
  // t = 2: m = 0.045 − 0.02 = 0.025, v = 0.000249750 + 0.00004 = 0.00028975,
  // m̂ = 0.025 / 0.19, v̂ = 0.00028975 / 0.001999.
  const double m_hat = 0.025 / 0.19, v_hat = 0.00028975 / 0.001999;
  const double expect = p0 - 0.05 - 0.05 * m_hat / std::sqrt(v_hat);
  EXPECT_NEAR(p.opacity_logits[0], expect, 2e-6);
  EXPECT_EQ(adam.steps()[0], 2u);
  // Zero gradients elsewhere: those parameters did not move (m = v = 0).
  const auto ref = make_params(1);
  EXPECT_EQ(p.means[0], ref.means[0]);
  EXPECT_EQ(p.rotations[0], ref.rotations[0]);
  EXPECT_EQ(p.sh, ref.sh);
}

TEST(SparseAdam, FirstStepUsesEachAttributesRate) {
  const AdamConfig c;
  SparseAdam adam(c, 1, 1);
  auto p = make_params(1, 1);
  const auto p0 = p;
  auto g = zero_grads(1, 1);
  g.means[0].setConstant(1.f);
  g.log_scales[0].setConstant(-2.f);
  g.rotations[0].setConstant(3.f);
  g.opacity_logits[0] = 4.f;
  for (auto& s : g.sh)
    s = 0.5f;
  adam.step(p, g, {1});
  // First Adam step: |Δ| = lr (m̂ / √v̂ = sign g).
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(p.means[0][d], p0.means[0][d] - c.lr_means, 1e-7);
    EXPECT_NEAR(p.log_scales[0][d], p0.log_scales[0][d] + c.lr_log_scales, 1e-7);
  }
  for (int d = 0; d < 4; ++d)
    EXPECT_NEAR(p.rotations[0][d], p0.rotations[0][d] - c.lr_rotations, 1e-7);
  EXPECT_NEAR(p.opacity_logits[0], p0.opacity_logits[0] - c.lr_opacity, 1e-7);
  for (int k = 0; k < 12; ++k)
    EXPECT_NEAR(p.sh[k], p0.sh[k] - (k < 3 ? c.lr_sh_dc : c.lr_sh_rest), 1e-8) << k;
}

TEST(SparseAdam, NonUpdatedGaussiansUntouched) {
  SparseAdam adam({}, 1, 3);
  auto p = make_params(3, 1);
  auto g = zero_grads(3, 1);
  for (std::size_t i = 0; i < 3; ++i) {
    g.means[i].setConstant(0.3f);
    g.opacity_logits[i] = -1.f;
    for (auto* s = g.sh_of(i); s != g.sh_of(i) + 12; ++s)
      *s = 0.2f;
  }
  const std::vector<std::uint8_t> upd{1, 0, 1};
  adam.step(p, g, upd);  // moments of 0 and 2 non-zero now
  const auto before = p;
  const auto m_before = adam.first_moments(), v_before = adam.second_moments();
  const auto stats = adam.step(p, g, {0, 0, 1});
  EXPECT_EQ(stats.updated, 1u);
  for (std::size_t i : {0u, 1u}) {
    EXPECT_EQ(p.means[i], before.means[i]);
    EXPECT_EQ(p.opacity_logits[i], before.opacity_logits[i]);
    EXPECT_EQ(adam.first_moments().means[i], m_before.means[i]);
    EXPECT_EQ(adam.second_moments().opacity_logits[i], v_before.opacity_logits[i]);
    for (int k = 0; k < 12; ++k)
      EXPECT_EQ(p.sh_of(i)[k], before.sh_of(i)[k]);
  }
  EXPECT_NE(p.means[2], before.means[2]);
  EXPECT_EQ(adam.steps(), (std::vector<std::uint32_t>{1, 0, 2}));
  EXPECT_EQ(adam.total_steps(), 2u);
  EXPECT_EQ(adam.first_moments().means[1], Gaussians::Vec3::Zero());
}

TEST(SparseAdam, PerGaussianBiasCorrection) {
  // Gaussian 0 is updated 1000 times; Gaussian 1 first at step 1001. Its first update is
  // the textbook first Adam step (lr · sign g), exactly as Gaussian 0's was; a global-step
  // correction would have made it ≈ 3.16 lr.
  SparseAdam adam({}, 0, 2);
  auto p = make_params(2);
  auto g = zero_grads(2);
  g.opacity_logits = {0.7f, 0.7f};
  const float o0 = p.opacity_logits[0];
  adam.step(p, g, {1, 0});
  const float first_step0 = o0 - p.opacity_logits[0];
  for (int s = 1; s < 1000; ++s)
    adam.step(p, g, {1, 0});
  EXPECT_EQ(adam.steps()[0], 1000u);
  EXPECT_EQ(adam.steps()[1], 0u);
  const float o1 = p.opacity_logits[1];
  adam.step(p, g, {0, 1});
  EXPECT_NEAR(o1 - p.opacity_logits[1], first_step0, 1e-7);
  EXPECT_NEAR(first_step0, adam.config().lr_opacity, 1e-7);
  // reset() makes the next step a first step again.
  adam.step(p, g, {0, 1});
  adam.reset({0, 1});
  EXPECT_EQ(adam.steps()[1], 0u);
  const float o2 = p.opacity_logits[1];
  g.opacity_logits[1] = -3.f;
  adam.step(p, g, {0, 1});
  EXPECT_NEAR(p.opacity_logits[1] - o2, adam.config().lr_opacity, 1e-7);
}

TEST(SparseAdam, StateFollowsKeepIfAndAppend) {
  SparseAdam adam({}, 0, 4);
  auto p = make_params(4);
  auto g = zero_grads(4);
  for (std::size_t i = 0; i < 4; ++i)
    g.means[i].setConstant(0.1f * float(i + 1));
  adam.step(p, g, {1, 1, 1, 1});
  adam.step(p, g, {0, 1, 0, 1});
  const auto m = adam.first_moments();
  const auto steps = adam.steps();
  const std::vector<std::uint8_t> keep{1, 0, 1, 1};
  adam.keep_if(keep);
  p.keep_if(keep);
  ASSERT_EQ(adam.size(), 3u);
  const std::size_t kept[3] = {0, 2, 3};
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(adam.first_moments().means[j], m.means[kept[j]]);
    EXPECT_EQ(adam.steps()[j], steps[kept[j]]);
  }
  adam.append(2);
  Gaussians extra = make_params(2);
  p.append(extra);
  ASSERT_EQ(adam.size(), 5u);
  EXPECT_EQ(adam.first_moments().rotations[4], Gaussians::Vec4::Zero());  // not identity
  EXPECT_EQ(adam.second_moments().means[3], Gaussians::Vec3::Zero());
  EXPECT_EQ(adam.steps()[4], 0u);
  auto g5 = zero_grads(5);
  EXPECT_EQ(adam.step(p, g5, std::vector<std::uint8_t>(5, 1)).updated, 5u);
  EXPECT_THROW(adam.step(p, g, std::vector<std::uint8_t>(5, 1)), std::invalid_argument);
  EXPECT_THROW(adam.keep_if({1, 0}), std::invalid_argument);
  Gaussians deg1(1);
  deg1.resize(5);
  EXPECT_THROW(adam.step(deg1, deg1, std::vector<std::uint8_t>(5, 1)), std::invalid_argument);
}

TEST(SparseAdam, ManyGaussiansMatchTheSingleGaussianRun) {
  // Exercises the parallel loop: every updated Gaussian must follow the 1-Gaussian run.
  const std::size_t n = 20000;
  SparseAdam big({}, 1, n), one({}, 1, 1);
  Gaussians p(1), q(1);
  p.resize(n);
  q.resize(1);
  Gaussians g(1), h(1);
  g.resize(n);
  h.resize(1);
  std::vector<std::uint8_t> upd(n);
  for (std::size_t i = 0; i < n; ++i)
    upd[i] = i % 3 != 0;
  for (int s = 0; s < 3; ++s) {
    const float v = 0.1f * float(s + 1);
    for (std::size_t i = 0; i < n; ++i) {
      g.means[i].setConstant(v);
      g.opacity_logits[i] = -v;
      for (int k = 0; k < 12; ++k)
        g.sh_of(i)[k] = v * float(k);
    }
    h.means[0].setConstant(v);
    h.opacity_logits[0] = -v;
    for (int k = 0; k < 12; ++k)
      h.sh[k] = v * float(k);
    EXPECT_EQ(big.step(p, g, upd).updated, n - (n + 2) / 3);
    one.step(q, h, {1});
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!upd[i]) {
      ASSERT_EQ(p.means[i], Gaussians::Vec3::Zero());
      continue;
    }
    ASSERT_EQ(p.means[i], q.means[0]) << i;
    ASSERT_EQ(p.opacity_logits[i], q.opacity_logits[0]) << i;
    for (int k = 0; k < 12; ++k)
      ASSERT_EQ(p.sh_of(i)[k], q.sh[k]) << i;
  }
}

TEST(SparseAdam, NonFiniteGradientsSkippedAndCounted) {
  SparseAdam adam({}, 0, 3);
  auto p = make_params(3);
  const auto before = p;
  auto g = zero_grads(3);
  g.opacity_logits = {1.f, std::numeric_limits<float>::quiet_NaN(), 1.f};
  g.sh[2 * 3 + 1] = std::numeric_limits<float>::infinity();
  const auto stats = adam.step(p, g, {1, 1, 1});
  EXPECT_EQ(stats.updated, 1u);
  EXPECT_EQ(stats.skipped_nonfinite, 2u);
  EXPECT_EQ(p.opacity_logits[1], before.opacity_logits[1]);
  EXPECT_EQ(p.opacity_logits[2], before.opacity_logits[2]);
  EXPECT_EQ(adam.steps(), (std::vector<std::uint32_t>{1, 0, 0}));
  EXPECT_EQ(adam.first_moments().opacity_logits[1], 0.f);
}

}  // namespace
}  // namespace rmgs::render
