// PSNR, SSIM (eval/image_metrics.hpp) and the held-out view report (eval/heldout_report.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "eval/heldout_report.hpp"
#include "eval/image_metrics.hpp"

namespace {

using rmgs::eval::RgbImage;

RgbImage random_image(int w, int h, std::mt19937& rng, float lo = 0.f, float hi = 1.f) {
  std::uniform_real_distribution<float> u(lo, hi);
  RgbImage im{w, h, std::vector<float>(std::size_t(w) * h * 3)};
  for (auto& v : im.rgb)
    v = u(rng);
  return im;
}

// Every value moved by exactly ±delta (random sign): MSE = delta² exactly (no clamping when
// the image stays in [delta, 1 - delta]).
RgbImage plus_minus(const RgbImage& ref, float delta, std::mt19937& rng) {
  std::bernoulli_distribution coin(0.5);
  RgbImage out = ref;
  for (auto& v : out.rgb)
    v += coin(rng) ? delta : -delta;
  return out;
}

RgbImage gaussian_noise(const RgbImage& ref, float sigma, std::mt19937& rng) {
  std::normal_distribution<float> n(0.f, sigma);
  RgbImage out = ref;
  for (auto& v : out.rgb)
    v = std::clamp(v + n(rng), 0.f, 1.f);
  return out;
}

// An independent, direct (non-separable, O(121) per pixel) SSIM: 11x11 Gaussian window
// (σ = 1.5, normalized), zero padding, C1 = 0.01², C2 = 0.03², mean over pixels × channels.
double naive_ssim(const RgbImage& x, const RgbImage& y) {
  double g[11], gs = 0;
  for (int i = 0; i < 11; ++i)
    gs += g[i] = std::exp(-double((i - 5) * (i - 5)) / (2 * 1.5 * 1.5));
  for (double& v : g)
    v /= gs;
  const double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03;
  const auto at = [&](const RgbImage& im, int u, int v, int c) {
    if (u < 0 || v < 0 || u >= im.width || v >= im.height) return 0.0;
    return double(im.rgb[(std::size_t(v) * im.width + u) * 3 + c]);
  };
  double sum = 0;
  for (int c = 0; c < 3; ++c)
    for (int v = 0; v < x.height; ++v)
      for (int u = 0; u < x.width; ++u) {
        double mx = 0, my = 0, xx = 0, yy = 0, xy = 0;
        for (int j = -5; j <= 5; ++j)
          for (int i = -5; i <= 5; ++i) {
            const double w = g[i + 5] * g[j + 5], a = at(x, u + i, v + j, c),
                         b = at(y, u + i, v + j, c);
            mx += w * a;
            my += w * b;
            xx += w * a * a;
            yy += w * b * b;
            xy += w * a * b;
          }
        const double sx = xx - mx * mx, sy = yy - my * my, sxy = xy - mx * my;
        sum += (2 * mx * my + C1) * (2 * sxy + C2) / ((mx * mx + my * my + C1) * (sx + sy + C2));
      }
  return sum / (3.0 * x.width * x.height);
}

TEST(ImageMetrics, PsnrOfIdenticalImagesIsTheCap) {
  std::mt19937 rng(1);
  const RgbImage a = random_image(32, 24, rng);
  EXPECT_EQ(rmgs::eval::psnr(a, a), rmgs::eval::kPsnrCapDb);
}

TEST(ImageMetrics, PsnrMatchesKnownMse) {
  std::mt19937 rng(2);
  const RgbImage ref = random_image(40, 30, rng, 0.2f, 0.8f);
  for (const float delta : {0.01f, 0.05f, 0.1f}) {
    const double mse = double(delta) * double(delta);
    EXPECT_NEAR(rmgs::eval::psnr(plus_minus(ref, delta, rng), ref), 10 * std::log10(1 / mse), 1e-4)
        << delta;
  }
  // Random noise: against the MSE computed here.
  const RgbImage noisy = gaussian_noise(ref, 0.07f, rng);
  double se = 0;
  for (std::size_t i = 0; i < ref.rgb.size(); ++i)
    se += std::pow(double(noisy.rgb[i]) - double(ref.rgb[i]), 2);
  EXPECT_NEAR(rmgs::eval::psnr(noisy, ref), 10 * std::log10(ref.rgb.size() / se), 1e-9);
}

TEST(ImageMetrics, PsnrMaskAndClamping) {
  RgbImage ref{2, 1, {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f}};
  RgbImage ren = ref;
  ren.rgb[3] = 0.6f;  // pixel 1 differs in one channel: MSE over both pixels = 0.01 / 6
  EXPECT_NEAR(rmgs::eval::psnr(ren, ref), 10 * std::log10(6 / 0.01), 1e-4);
  EXPECT_EQ(rmgs::eval::psnr(ren, ref, {1, 0}), rmgs::eval::kPsnrCapDb);  // only pixel 0
  EXPECT_NEAR(rmgs::eval::psnr(ren, ref, {0, 1}), 10 * std::log10(3 / 0.01), 1e-4);
  // Overshoot beyond 1 is clamped: 1.3 against 1.0 is a perfect match.
  const RgbImage white{1, 1, {1.f, 1.f, 1.f}}, over{1, 1, {1.3f, 1.f, 1.f}};
  EXPECT_EQ(rmgs::eval::psnr(over, white), rmgs::eval::kPsnrCapDb);
}

TEST(ImageMetrics, Rgb8Conversion) {
  const RgbImage im = rmgs::eval::rgb8_to_image({0, 51, 255}, 1, 1);
  EXPECT_FLOAT_EQ(im.rgb[0], 0.f);
  EXPECT_FLOAT_EQ(im.rgb[1], 0.2f);
  EXPECT_FLOAT_EQ(im.rgb[2], 1.f);
  EXPECT_THROW(rmgs::eval::rgb8_to_image({0, 0}, 1, 1), std::invalid_argument);
}

TEST(ImageMetrics, SsimOfIdenticalImagesIsOneAndDecreasesWithNoise) {
  std::mt19937 rng(3);
  const RgbImage ref = random_image(48, 36, rng);
  EXPECT_NEAR(rmgs::eval::ssim(ref, ref), 1.0, 1e-12);
  double last = 1.0;
  for (const float sigma : {0.01f, 0.03f, 0.1f, 0.3f}) {
    const double s = rmgs::eval::ssim(gaussian_noise(ref, sigma, rng), ref);
    EXPECT_LT(s, last) << sigma;
    last = s;
  }
  EXPECT_LT(last, 0.8);  // the reference is itself noise (variance 1/12), so SSIM stays high
}

TEST(ImageMetrics, SsimMatchesDirectReference) {
  std::mt19937 rng(4);
  const RgbImage a = random_image(23, 17, rng);  // odd sizes, smaller than 2 windows
  const RgbImage b = gaussian_noise(a, 0.15f, rng);
  const double s = rmgs::eval::ssim(b, a);
  EXPECT_NEAR(s, naive_ssim(b, a), 1e-9);
  EXPECT_LT(s, 0.99);
  // Not symmetric in general only through the clamping; here both are in [0, 1].
  EXPECT_NEAR(rmgs::eval::ssim(a, b), s, 1e-9);
}

TEST(ImageMetrics, InvalidInputsThrow) {
  std::mt19937 rng(5);
  const RgbImage a = random_image(4, 4, rng), b = random_image(4, 3, rng);
  EXPECT_THROW(rmgs::eval::psnr(a, b), std::invalid_argument);
  EXPECT_THROW(rmgs::eval::ssim(a, b), std::invalid_argument);
  EXPECT_THROW(rmgs::eval::psnr(a, a, std::vector<std::uint8_t>(16, 0)), std::invalid_argument);
  EXPECT_THROW(rmgs::eval::psnr(a, a, std::vector<std::uint8_t>(5, 1)), std::invalid_argument);
  RgbImage nan = a;
  nan.rgb[7] = NAN;
  EXPECT_THROW(rmgs::eval::ssim(nan, a), std::invalid_argument);
  EXPECT_THROW(rmgs::eval::psnr(RgbImage{}, RgbImage{}), std::invalid_argument);
}

rmgs::eval::HeldoutView view(const std::string& name, std::int64_t stamp, float delta,
                             std::mt19937& rng) {
  rmgs::eval::HeldoutView v;
  v.name = name;
  v.stamp_ns = stamp;
  v.reference = random_image(32, 32, rng, 0.2f, 0.8f);
  v.rendered = plus_minus(v.reference, delta, rng);
  return v;
}

TEST(HeldoutReport, ExposureAlignmentFitsOneGain) {
  // A render at 0.8 of the reference's brightness: the gain 1.25 restores it exactly, so the
  // aligned PSNR is capped while the raw one is not; a render with structure errors keeps
  // them after alignment.
  rmgs::eval::HeldoutView v;
  v.name = "kf_1";
  v.reference.width = v.rendered.width = 16;
  v.reference.height = v.rendered.height = 8;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.1f, 0.7f);
  for (int i = 0; i < 16 * 8 * 3; ++i) {
    v.reference.rgb.push_back(u(rng));
    v.rendered.rgb.push_back(0.8f * v.reference.rgb.back());
  }
  auto r = rmgs::eval::evaluate_heldout({v});
  EXPECT_NEAR(r.views[0].gain, 1.25, 1e-5);
  EXPECT_LT(r.views[0].psnr, 30.0);
  EXPECT_GT(r.views[0].psnr_aligned, 90.0);
  EXPECT_NEAR(r.views[0].ssim_aligned, 1.0, 1e-4);
  for (std::size_t i = 0; i < v.rendered.rgb.size(); i += 7)
    v.rendered.rgb[i] = 0.f;  // structure the gain cannot fix
  r = rmgs::eval::evaluate_heldout({v});
  EXPECT_LT(r.views[0].psnr_aligned, 25.0);
  EXPECT_GE(r.views[0].psnr_aligned, r.views[0].psnr);
}

TEST(HeldoutReport, MeansTableAndJson) {
  std::mt19937 rng(6);
  const std::vector<rmgs::eval::HeldoutView> views = {view("kf_3", 100, 0.1f, rng),
                                                      view("kf_9", 200, 0.01f, rng)};
  const auto r = rmgs::eval::evaluate_heldout(views);
  ASSERT_EQ(r.views.size(), 2u);
  EXPECT_NEAR(r.views[0].psnr, 20.0, 1e-4);
  EXPECT_NEAR(r.views[1].psnr, 40.0, 1e-3);
  EXPECT_NEAR(r.psnr_mean, 30.0, 1e-3);
  EXPECT_NEAR(r.ssim_mean, (r.views[0].ssim + r.views[1].ssim) / 2, 1e-12);
  EXPECT_LT(r.views[0].ssim, r.views[1].ssim);
  EXPECT_EQ(r.lpips_note, "LPIPS: not computed (no model path given)");

  const std::string md = rmgs::eval::format_heldout_markdown(r);
  std::istringstream in(md);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);)
    lines.push_back(l);
  ASSERT_EQ(lines.size(), 8u) << md;
  EXPECT_EQ(lines[0],
            "| view | stamp_ns | PSNR (dB) | SSIM | gain | PSNR aligned | SSIM aligned |");
  EXPECT_EQ(lines[1], "|---|---:|---:|---:|---:|---:|---:|");
  char row[160];
  std::snprintf(row, sizeof row, "| kf_3 | 100 | 20.00 | %.4f | %.4f | %.2f | %.4f |",
                r.views[0].ssim, r.views[0].gain, r.views[0].psnr_aligned, r.views[0].ssim_aligned);
  EXPECT_EQ(lines[2], row);
  std::snprintf(row, sizeof row, "| mean | | 30.00 | %.4f | | %.2f | %.4f |", r.ssim_mean,
                r.psnr_aligned_mean, r.ssim_aligned_mean);
  EXPECT_EQ(lines[4], row);
  EXPECT_EQ(lines[5], "");
  EXPECT_EQ(lines[6], "LPIPS: not computed (no model path given)");
  std::snprintf(row, sizeof row, "psnr_mean=%.4f ssim_mean=%.4f", r.psnr_mean, r.ssim_mean);
  EXPECT_EQ(lines[7], row);

  const auto j = rmgs::eval::heldout_report_json(r);
  EXPECT_EQ(j.at("view_count").get<int>(), 2);
  EXPECT_DOUBLE_EQ(j.at("psnr_mean").get<double>(), r.psnr_mean);
  EXPECT_DOUBLE_EQ(j.at("ssim_mean").get<double>(), r.ssim_mean);
  EXPECT_TRUE(j.at("lpips_mean").is_null());
  EXPECT_DOUBLE_EQ(j.at("psnr_aligned_mean").get<double>(), r.psnr_aligned_mean);
  EXPECT_DOUBLE_EQ(j.at("views").at(0).at("gain").get<double>(), r.views[0].gain);
  EXPECT_EQ(j.at("views").at(1).at("name").get<std::string>(), "kf_9");
  EXPECT_EQ(j.at("views").at(1).at("stamp_ns").get<std::int64_t>(), 200);
  // Identical images: the capped PSNR keeps the JSON a number.
  auto same = views;
  same[0].rendered = same[0].reference;
  const auto js = rmgs::eval::heldout_report_json(rmgs::eval::evaluate_heldout(same));
  EXPECT_DOUBLE_EQ(js.at("views").at(0).at("psnr").get<double>(), rmgs::eval::kPsnrCapDb);
}

TEST(HeldoutReport, ErrorsNameTheViewAndLpipsIsNotFaked) {
  std::mt19937 rng(7);
  EXPECT_THROW(rmgs::eval::evaluate_heldout({}), std::invalid_argument);
  auto views = std::vector<rmgs::eval::HeldoutView>{view("kf_1", 1, 0.05f, rng)};
  rmgs::eval::HeldoutEvalOptions opt;
  opt.lpips_model_path = "/models/lpips.onnx";
  EXPECT_THROW(rmgs::eval::evaluate_heldout(views, opt), std::runtime_error);
  views[0].rendered.width = 31;
  try {
    rmgs::eval::evaluate_heldout(views);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kf_1"), std::string::npos) << e.what();
  }
}

}  // namespace
