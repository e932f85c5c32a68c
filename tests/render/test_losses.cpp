// L1, depth L1 and the combined loss: values, finite-difference gradients (in double),
// masks and input checks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "render/losses.hpp"

namespace rmgs::render {
namespace {

std::vector<double> random_image(std::size_t n, std::mt19937& rng, double lo = 0, double hi = 1) {
  std::uniform_real_distribution<double> d(lo, hi);
  std::vector<double> v(n);
  for (auto& x : v)
    x = d(rng);
  return v;
}

std::vector<std::uint8_t> random_mask(std::size_t n, std::mt19937& rng, double p_in = 0.6) {
  std::bernoulli_distribution d(p_in);
  std::vector<std::uint8_t> m(n);
  for (auto& x : m)
    x = d(rng) ? 255 : 0;  // any non-zero is inside
  return m;
}

// Central differences of f (pred) around pred, compared with the analytic gradient.
template <class F>
void expect_fd_gradient(F f, std::vector<double> pred, const std::vector<double>& grad,
                        double tol) {
  const double h = 1e-6;
  for (std::size_t i = 0; i < pred.size(); ++i) {
    const double x = pred[i];
    pred[i] = x + h;
    const double fp = f(pred);
    pred[i] = x - h;
    const double fm = f(pred);
    pred[i] = x;
    EXPECT_NEAR(grad[i], (fp - fm) / (2 * h), tol) << "element " << i;
  }
}

TEST(LossL1, ValueGradientAndMask) {
  const int W = 13, H = 9, C = 3;
  std::mt19937 rng(1);
  const auto pred = random_image(W * H * C, rng), target = random_image(W * H * C, rng);
  const auto mask = random_mask(W * H, rng);
  double expect = 0;
  int count = 0;
  for (int p = 0; p < W * H; ++p)
    if (mask[p])
      for (int c = 0; c < C; ++c)
        expect += std::abs(pred[p * C + c] - target[p * C + c]), ++count;
  expect /= count;

  std::vector<double> grad(pred.size(), 0.5);  // accumulates onto what is there
  const double l =
      l1_loss<double>({pred, W, H, C}, {target, W, H, C}, {mask, W, H}, grad.data(), 2.0);
  EXPECT_NEAR(l, expect, 1e-12);
  for (auto& g : grad)
    g = (g - 0.5) / 2.0;
  for (int p = 0; p < W * H; ++p) {
    if (!mask[p]) {
      for (int c = 0; c < C; ++c)
        EXPECT_EQ(grad[p * C + c], 0.0);
    }
  }
  expect_fd_gradient(
      [&](const std::vector<double>& x) {
        return l1_loss<double>({x, W, H, C}, {target, W, H, C}, {mask, W, H});
      },
      pred, grad, 1e-7);
}

TEST(LossL1, EmptyMaskIsAllPixelsAndFloatAgrees) {
  const int W = 7, H = 5, C = 3;
  std::mt19937 rng(2);
  const auto pred = random_image(W * H * C, rng), target = random_image(W * H * C, rng);
  const std::vector<std::uint8_t> ones(W * H, 1);
  const double a = l1_loss<double>({pred, W, H, C}, {target, W, H, C}, {});
  const double b = l1_loss<double>({pred, W, H, C}, {target, W, H, C}, {ones, W, H});
  EXPECT_DOUBLE_EQ(a, b);
  std::vector<float> pf(pred.begin(), pred.end()), tf(target.begin(), target.end());
  EXPECT_NEAR(l1_loss<float>({pf, W, H, C}, {tf, W, H, C}, {}), a, 1e-6);
  // Nothing inside: 0 and no gradient.
  const std::vector<std::uint8_t> none(W * H, 0);
  std::vector<double> grad(pred.size(), 0.0);
  EXPECT_EQ(l1_loss<double>({pred, W, H, C}, {target, W, H, C}, {none, W, H}, grad.data()), 0.0);
  for (double g : grad)
    EXPECT_EQ(g, 0.0);
}

TEST(LossL1, OutsideMaskDoesNotChangeValue) {
  const int W = 6, H = 4, C = 3;
  std::mt19937 rng(3);
  auto pred = random_image(W * H * C, rng), target = random_image(W * H * C, rng);
  const auto mask = random_mask(W * H, rng);
  const double a = l1_loss<double>({pred, W, H, C}, {target, W, H, C}, {mask, W, H});
  for (int p = 0; p < W * H; ++p)
    if (!mask[p])
      for (int c = 0; c < C; ++c)
        pred[p * C + c] += 5.0, target[p * C + c] -= 3.0;
  EXPECT_DOUBLE_EQ(l1_loss<double>({pred, W, H, C}, {target, W, H, C}, {mask, W, H}), a);
}

TEST(LossDepthL1, IgnoresMissingDepthAndMask) {
  const int W = 13, H = 9;
  std::mt19937 rng(4);
  const auto pred = random_image(W * H, rng, 0.5, 5.0);
  auto target = random_image(W * H, rng, 0.5, 5.0);
  for (int p = 0; p < W * H; p += 4)
    target[p] = 0.0;  // no measurement
  target[1] = std::nan("");
  const auto mask = random_mask(W * H, rng);
  double expect = 0;
  int count = 0;
  for (int p = 0; p < W * H; ++p)
    if (mask[p] && target[p] > 0) expect += std::abs(pred[p] - target[p]), ++count;
  expect /= count;
  std::vector<double> grad(pred.size(), 0.0);
  const double l =
      depth_l1_loss<double>({pred, W, H, 1}, {target, W, H, 1}, {mask, W, H}, grad.data());
  EXPECT_NEAR(l, expect, 1e-12);
  for (int p = 0; p < W * H; ++p)
    if (!mask[p] || !(target[p] > 0)) {
      EXPECT_EQ(grad[p], 0.0);
    }
  expect_fd_gradient(
      [&](const std::vector<double>& x) {
        return depth_l1_loss<double>({x, W, H, 1}, {target, W, H, 1}, {mask, W, H});
      },
      pred, grad, 1e-7);
  EXPECT_THROW(depth_l1_loss<double>({pred, W, H / 3, 3}, {pred, W, H / 3, 3}, {}),
               std::invalid_argument);
}

TEST(LossCombined, WeightsAndGradient) {
  const int W = 13, H = 9, C = 3;
  std::mt19937 rng(5);
  const auto pred = random_image(W * H * C, rng), target = random_image(W * H * C, rng);
  const auto pd = random_image(W * H, rng, 1, 3), td = random_image(W * H, rng, 1, 3);
  const auto mask = random_mask(W * H, rng, 0.8);
  const LossWeights w;  // 0.8, 0.2, 0.1
  EXPECT_DOUBLE_EQ(w.rgb, 0.8);
  EXPECT_DOUBLE_EQ(w.ssim, 0.2);
  std::vector<double> g_rgb(pred.size(), 0.0), g_d(pd.size(), 0.0);
  const auto terms =
      combined_loss<double>({pred, W, H, C}, {target, W, H, C}, {pd, W, H, 1}, {td, W, H, 1},
                            {mask, W, H}, w, g_rgb.data(), g_d.data());
  const MaskView m(mask, W, H);
  EXPECT_DOUBLE_EQ(terms.l1, l1_loss<double>({pred, W, H, C}, {target, W, H, C}, m));
  EXPECT_DOUBLE_EQ(terms.ssim, ssim<double>({pred, W, H, C}, {target, W, H, C}, m));
  EXPECT_DOUBLE_EQ(terms.depth_l1, depth_l1_loss<double>({pd, W, H, 1}, {td, W, H, 1}, m));
  EXPECT_NEAR(terms.total, 0.8 * terms.l1 + 0.2 * (1 - terms.ssim) + 0.1 * terms.depth_l1, 1e-12);
  const auto total = [&](const std::vector<double>& rgb, const std::vector<double>& d) {
    return combined_loss<double>({rgb, W, H, C}, {target, W, H, C}, {d, W, H, 1}, {td, W, H, 1}, m,
                                 w)
        .total;
  };
  expect_fd_gradient([&](const std::vector<double>& x) { return total(x, pd); }, pred, g_rgb, 1e-7);
  expect_fd_gradient([&](const std::vector<double>& x) { return total(pred, x); }, pd, g_d, 1e-7);
  // No depth given: the term is skipped.
  const auto no_depth = combined_loss<double>({pred, W, H, C}, {target, W, H, C}, {}, {}, m, w);
  EXPECT_EQ(no_depth.depth_l1, 0.0);
  EXPECT_NEAR(no_depth.total, terms.total - 0.1 * terms.depth_l1, 1e-12);
}

TEST(LossInputs, MismatchedSizesThrow) {
  std::vector<float> a(12 * 3), b(12 * 3), small(6 * 3);
  std::vector<std::uint8_t> m(11);
  EXPECT_THROW(l1_loss<float>({a, 4, 3, 3}, {small, 2, 3, 3}, {}), std::invalid_argument);
  EXPECT_THROW(l1_loss<float>({a, 4, 3, 3}, {b, 4, 3, 3}, {m.data(), 4, 2}), std::invalid_argument);
  EXPECT_THROW(ImageView(a, 5, 3, 3), std::invalid_argument);
  EXPECT_THROW(MaskView(m, 4, 3), std::invalid_argument);
  EXPECT_THROW(ssim<float>({a, 4, 3, 3}, {b, 4, 3, 1}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::render
