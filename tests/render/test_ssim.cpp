// SSIM: against a naive per-pixel windowed computation, identity, finite-difference
// gradients in double, masks, and the 640x512 timing.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "render/losses.hpp"

namespace rmgs::render {
namespace {

std::vector<double> random_image(std::size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<double> d(0, 1);
  std::vector<double> v(n);
  for (auto& x : v)
    x = d(rng);
  return v;
}

// Direct 2D window sums with zero padding, masked pixels zeroed (the documented rule).
double naive_ssim(const std::vector<double>& x, const std::vector<double>& y, int W, int H, int C,
                  const std::vector<std::uint8_t>& mask) {
  double g[11], sum = 0;
  for (int k = 0; k < 11; ++k)
    sum += g[k] = std::exp(-(k - 5.0) * (k - 5.0) / (2 * 1.5 * 1.5));
  for (double& v : g)
    v /= sum;
  const auto in = [&](int u, int v) { return mask.empty() || mask[v * W + u] != 0; };
  double total = 0;
  int count = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      if (!in(u, v)) continue;
      for (int c = 0; c < C; ++c) {
        double mx = 0, my = 0, xx = 0, yy = 0, xy = 0;
        for (int dy = -5; dy <= 5; ++dy)
          for (int dx = -5; dx <= 5; ++dx) {
            const int uu = u + dx, vv = v + dy;
            if (uu < 0 || vv < 0 || uu >= W || vv >= H || !in(uu, vv)) continue;
            const double w = g[dy + 5] * g[dx + 5];
            const double a = x[(vv * W + uu) * C + c], b = y[(vv * W + uu) * C + c];
            mx += w * a, my += w * b, xx += w * a * a, yy += w * b * b, xy += w * a * b;
          }
        const double C1 = 1e-4, C2 = 9e-4;
        const double sxx = xx - mx * mx, syy = yy - my * my, sxy = xy - mx * my;
        total +=
            (2 * mx * my + C1) * (2 * sxy + C2) / ((mx * mx + my * my + C1) * (sxx + syy + C2));
        ++count;
      }
    }
  return count ? total / count : 1.0;
}

TEST(Ssim, WindowIsNormalizedGaussian) {
  const double* w = ssim_window<double>();
  double s = 0;
  for (int k = 0; k < 11; ++k)
    s += w[k];
  EXPECT_NEAR(s, 1.0, 1e-15);
  EXPECT_NEAR(w[5] / w[4], std::exp(1.0 / 4.5), 1e-12);
  EXPECT_EQ(w[0], w[10]);
}

TEST(Ssim, IdenticalImagesGiveOne) {
  const int W = 20, H = 16, C = 3;
  std::mt19937 rng(1);
  const auto x = random_image(W * H * C, rng);
  std::vector<double> grad(x.size(), 0.0);
  EXPECT_NEAR(ssim<double>({x, W, H, C}, {x, W, H, C}, {}, grad.data()), 1.0, 1e-12);
  for (double g : grad)
    EXPECT_NEAR(g, 0.0, 1e-10);  // a maximum
  std::vector<float> xf(x.begin(), x.end());
  EXPECT_NEAR(ssim<float>({xf, W, H, C}, {xf, W, H, C}, {}), 1.0f, 1e-5);
}

TEST(Ssim, MatchesNaiveWindowedComputation) {
  const int W = 23, H = 17, C = 3;
  std::mt19937 rng(2);
  const auto x = random_image(W * H * C, rng);
  auto y = x;
  for (auto& v : y)
    v = std::clamp(v + 0.2 * (random_image(1, rng)[0] - 0.5), 0.0, 1.0);
  const double s = ssim<double>({x, W, H, C}, {y, W, H, C}, {});
  EXPECT_NEAR(s, naive_ssim(x, y, W, H, C, {}), 1e-12);
  EXPECT_GT(s, 0.3);
  EXPECT_LT(s, 0.99);
  std::bernoulli_distribution in(0.7);
  std::vector<std::uint8_t> mask(W * H);
  for (auto& m : mask)
    m = in(rng);
  EXPECT_NEAR(ssim<double>({x, W, H, C}, {y, W, H, C}, {mask, W, H}),
              naive_ssim(x, y, W, H, C, mask), 1e-12);
  // Float (the training type) agrees with double.
  std::vector<float> xf(x.begin(), x.end()), yf(y.begin(), y.end());
  EXPECT_NEAR(ssim<float>({xf, W, H, C}, {yf, W, H, C}, {}), s, 1e-5);
}

TEST(Ssim, GradientMatchesFiniteDifferences) {
  const int W = 13, H = 9, C = 3;
  std::mt19937 rng(3);
  const auto x = random_image(W * H * C, rng), y = random_image(W * H * C, rng);
  for (const bool masked : {false, true}) {
    std::vector<std::uint8_t> mask;
    if (masked) {
      std::bernoulli_distribution in(0.6);
      mask.resize(W * H);
      for (auto& m : mask)
        m = in(rng);
    }
    const MaskView m(mask, W, H);
    std::vector<double> grad(x.size(), 0.0);
    ssim<double>({x, W, H, C}, {y, W, H, C}, m, grad.data(), 1.5);
    auto p = x;
    const double h = 1e-6;
    double max_abs = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double v = p[i];
      p[i] = v + h;
      const double fp = 1 - ssim<double>({p, W, H, C}, {y, W, H, C}, m);
      p[i] = v - h;
      const double fm = 1 - ssim<double>({p, W, H, C}, {y, W, H, C}, m);
      p[i] = v;
      const double fd = 1.5 * (fp - fm) / (2 * h);
      EXPECT_NEAR(grad[i], fd, 1e-7 + 1e-5 * std::abs(fd)) << "element " << i;
      if (masked && !mask[i / C]) {
        EXPECT_EQ(grad[i], 0.0);
      }
      max_abs = std::max(max_abs, std::abs(grad[i]));
    }
    EXPECT_GT(max_abs, 1e-4);  // the check is not vacuous
  }
}

TEST(Ssim, FloatGradientAgreesWithDouble) {
  // The float path (the one training uses) on an image larger than a few row chunks.
  const int W = 97, H = 61, C = 3;
  std::mt19937 rng(6);
  const auto x = random_image(W * H * C, rng), y = random_image(W * H * C, rng);
  std::bernoulli_distribution in(0.8);
  std::vector<std::uint8_t> mask(W * H);
  for (auto& m : mask)
    m = in(rng);
  std::vector<double> gd(x.size(), 0.0);
  const double sd = ssim<double>({x, W, H, C}, {y, W, H, C}, {mask, W, H}, gd.data());
  std::vector<float> xf(x.begin(), x.end()), yf(y.begin(), y.end()), gf(x.size(), 0.f);
  const float sf = ssim<float>({xf, W, H, C}, {yf, W, H, C}, {mask, W, H}, gf.data());
  EXPECT_NEAR(sf, sd, 1e-5);
  double max_g = 0, max_err = 0;
  for (std::size_t i = 0; i < gd.size(); ++i) {
    max_g = std::max(max_g, std::abs(gd[i]));
    max_err = std::max(max_err, std::abs(gd[i] - double(gf[i])));
  }
  EXPECT_LT(max_err, 1e-3 * max_g);
}

TEST(Ssim, OutsideMaskDoesNotMatter) {
  const int W = 16, H = 12, C = 3;
  std::mt19937 rng(4);
  auto x = random_image(W * H * C, rng), y = random_image(W * H * C, rng);
  std::vector<std::uint8_t> mask(W * H, 0);
  for (int v = 3; v < 10; ++v)
    for (int u = 2; u < 12; ++u)
      mask[v * W + u] = 1;
  std::vector<double> g1(x.size(), 0.0), g2(x.size(), 0.0);
  const double a = ssim<double>({x, W, H, C}, {y, W, H, C}, {mask, W, H}, g1.data());
  for (int p = 0; p < W * H; ++p)
    if (!mask[p])
      for (int c = 0; c < C; ++c)
        x[p * C + c] = 0.9, y[p * C + c] = 0.1;
  const double b = ssim<double>({x, W, H, C}, {y, W, H, C}, {mask, W, H}, g2.data());
  EXPECT_DOUBLE_EQ(a, b);
  for (std::size_t i = 0; i < g1.size(); ++i)
    EXPECT_DOUBLE_EQ(g1[i], g2[i]);
  // An all-ones mask is the reference (no mask).
  const std::vector<std::uint8_t> ones(W * H, 1);
  EXPECT_DOUBLE_EQ(ssim<double>({x, W, H, C}, {y, W, H, C}, {ones, W, H}),
                   ssim<double>({x, W, H, C}, {y, W, H, C}, {}));
}

TEST(Ssim, Timing640x512ForwardBackward) {
  const int W = 640, H = 512, C = 3;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> d(0, 1);
  std::vector<float> x(W * H * C), y(W * H * C), grad(W * H * C, 0.f);
  for (auto& v : x)
    v = d(rng);
  for (auto& v : y)
    v = d(rng);
  ssim<float>({x, W, H, C}, {y, W, H, C}, {}, grad.data());  // warm-up (TBB pool, pages)
  double best_fb = 1e9, best_f = 1e9;
  for (int rep = 0; rep < 5; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    ssim<float>({x, W, H, C}, {y, W, H, C}, {}, grad.data());
    auto t1 = std::chrono::steady_clock::now();
    ssim<float>({x, W, H, C}, {y, W, H, C}, {});
    auto t2 = std::chrono::steady_clock::now();
    best_fb = std::min(best_fb, std::chrono::duration<double, std::milli>(t1 - t0).count());
    best_f = std::min(best_f, std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  std::printf("SSIM 640x512x3: forward %.2f ms, forward+backward %.2f ms (best of 5)\n", best_f,
              best_fb);
  EXPECT_LT(best_fb, 1000.0);  // a sanity bound only; shared CI machines vary
}

}  // namespace
}  // namespace rmgs::render
