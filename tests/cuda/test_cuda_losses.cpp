// The GPU losses (cuda/losses.hpp) against render/losses.hpp on random images: values and
// accumulated gradients of L1, SSIM, depth L1 and their combination, with and without a
// mask; the support mask and its disk erosion against render::erode_mask.
#include <gtest/gtest.h>

#include <random>

#include "cuda/losses.hpp"
#include "cuda_test_util.hpp"
#include "render/image_view.hpp"

namespace rmgs::cuda::test {
namespace {

struct Images {
  int w, h;
  std::vector<float> pred, target, pred_d, target_d;
  std::vector<std::uint8_t> mask;
};

Images random_images(int w, int h, unsigned seed, bool with_mask) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  Images im{w, h, {}, {}, {}, {}, {}};
  const std::size_t n = std::size_t(w) * h;
  im.pred.resize(3 * n);
  im.target.resize(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    im.target[i] = U(rng);
    im.pred[i] = std::clamp(im.target[i] + 0.3f * (U(rng) - 0.5f), 0.f, 1.f);
  }
  im.pred_d.resize(n);
  im.target_d.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    im.pred_d[p] = 1.f + 4.f * U(rng);
    im.target_d[p] = U(rng) < 0.2f ? 0.f : 1.f + 4.f * U(rng);  // 0 = no measurement
  }
  if (with_mask) {
    im.mask.resize(n);
    for (std::size_t p = 0; p < n; ++p)
      im.mask[p] = U(rng) < 0.7f ? 1 : 0;
  }
  return im;
}

void compare(const Images& im, const render::LossWeights& wts, const std::string& what) {
  const int w = im.w, h = im.h;
  const std::size_t n = std::size_t(w) * h;
  const float gw = 0.5f;
  // CPU reference (grad buffers start non-zero: both must accumulate).
  std::vector<float> g_rgb(3 * n, 0.25f), g_d(n, -0.5f);
  const render::LossTerms ref = render::combined_loss(
      render::ImageView(im.pred, w, h, 3), render::ImageView(im.target, w, h, 3),
      render::ImageView(im.pred_d, w, h, 1), render::ImageView(im.target_d, w, h, 1),
      render::MaskView(im.mask, w, h), wts, g_rgb.data(), g_d.data(), gw);
  DeviceBuffer<float> p, t, pd, td, grgb, gd;
  DeviceBuffer<std::uint8_t> m;
  p.upload(im.pred);
  t.upload(im.target);
  pd.upload(im.pred_d);
  td.upload(im.target_d);
  grgb.upload(std::vector<float>(3 * n, 0.25f));
  gd.upload(std::vector<float>(n, -0.5f));
  if (!im.mask.empty()) m.upload(im.mask);
  LossScratch scratch;
  std::size_t masked = 0;
  const render::LossTerms got =
      combined_loss(p.data(), t.data(), pd.data(), td.data(), im.mask.empty() ? nullptr : m.data(),
                    w, h, wts, gw, grgb.data(), gd.data(), scratch, &masked);
  std::size_t inside = 0;
  for (std::size_t q = 0; q < n; ++q)
    inside += im.mask.empty() || im.mask[q];
  EXPECT_EQ(masked, inside) << what;
  EXPECT_NEAR(got.l1, ref.l1, 1e-6 + 1e-5 * std::abs(ref.l1)) << what;
  EXPECT_NEAR(got.ssim, ref.ssim, 1e-5) << what;
  EXPECT_NEAR(got.depth_l1, ref.depth_l1, 1e-6 + 1e-5 * std::abs(ref.depth_l1)) << what;
  EXPECT_NEAR(got.total, ref.total, 1e-5 + 1e-5 * std::abs(ref.total)) << what;
  EXPECT_LT(rel_err(grgb.to_host(), g_rgb), 1e-4) << what << " rgb gradient";
  EXPECT_LT(rel_err(gd.to_host(), g_d), 1e-4) << what << " depth gradient";
  // Outside the mask nothing was added.
  const std::vector<float> back = grgb.to_host();
  for (std::size_t q = 0; q < n && !im.mask.empty(); ++q) {
    if (!im.mask[q]) {
      ASSERT_EQ(back[3 * q], 0.25f) << what << " pixel " << q;
    }
  }
}

TEST(CudaLosses, MatchCpuPerTermAndCombined) {
  RMGS_REQUIRE_GPU();
  for (const auto& [w, h] : {std::pair{64, 48}, std::pair{37, 23}, std::pair{9, 130}}) {
    for (bool with_mask : {false, true}) {
      const Images im = random_images(w, h, unsigned(w * 7 + h), with_mask);
      const std::string what =
          std::to_string(w) + "x" + std::to_string(h) + (with_mask ? " masked" : "");
      compare(im, {1.0, 0.0, 0.0}, what + " L1");
      compare(im, {0.0, 1.0, 0.0}, what + " SSIM");
      compare(im, {0.0, 0.0, 1.0}, what + " depth");
      compare(im, {}, what + " default weights");
    }
  }
}

TEST(CudaLosses, EmptyMaskGivesZeroLossAndNoGradient) {
  RMGS_REQUIRE_GPU();
  Images im = random_images(20, 20, 3, true);
  std::fill(im.mask.begin(), im.mask.end(), 0);
  compare(im, {}, "all-zero mask");
}

TEST(CudaLosses, SupportAndErosionMatchCpu) {
  RMGS_REQUIRE_GPU();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  for (const auto& [w, h] : {std::pair{50, 40}, std::pair{17, 9}, std::pair{4, 4}}) {
    const std::size_t n = std::size_t(w) * h;
    std::vector<float> alpha(n);
    std::vector<std::uint8_t> vm(n);
    for (std::size_t p = 0; p < n; ++p) {
      alpha[p] = U(rng) < 0.1f ? 0.5f : U(rng);  // exactly the threshold at some pixels
      vm[p] = U(rng) < 0.9f;
    }
    std::vector<std::uint8_t> support(n);
    for (std::size_t p = 0; p < n; ++p)
      support[p] = alpha[p] > 0.5 && vm[p];
    DeviceBuffer<float> a;
    a.upload(alpha);
    DeviceBuffer<std::uint8_t> vmd, sd, ed;
    vmd.upload(vm);
    sd.resize(n);
    ed.resize(n);
    support_mask(a.data(), vmd.data(), 0.5, w, h, sd.data());
    EXPECT_EQ(sd.to_host(), support);
    for (int r : {0, 1, 2, 3, 5}) {
      erode_disk(sd.data(), w, h, r, ed.data());
      EXPECT_EQ(ed.to_host(),
                render::erode_mask(render::MaskView(support, w, h), r, render::Structuring::kDisk))
          << w << "x" << h << " r=" << r;
    }
  }
}

}  // namespace
}  // namespace rmgs::cuda::test
