// Float against double, determinism across runs and thread counts, per-Gaussian outputs,
// argument checks, and an opt-in timing (DISABLED_: run with --gtest_also_run_disabled_tests).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "render/cpu/rasterizer.hpp"
#include "render/cpu/simd_level.hpp"
#include "test_rasterizer_scenes.hpp"

namespace rmgs::render {
namespace {

template <class T>
ImageGradsT<T> random_image_grads(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<T> U(-1, 1);
  ImageGradsT<T> d;
  const std::size_t n = std::size_t(w) * h;
  for (std::size_t i = 0; i < 3 * n; ++i)
    d.rgb.push_back(U(rng));
  for (std::size_t i = 0; i < n; ++i)
    d.depth.push_back(U(rng));
  for (std::size_t i = 0; i < n; ++i)
    d.alpha.push_back(U(rng));
  return d;
}

TEST(RasterizerProperties, FloatMatchesDouble) {
  const Camera cam = test::make_camera(64, 48);
  test::SceneParams sp;
  sp.n = 60;
  const auto gd = test::random_scene(cam, sp, 4);
  const auto gf = gd.cast<float>();
  cpu::RasterOptions opt;
  opt.background = {0.1, 0.2, 0.3};
  const auto a = cpu::forward(gd, cam, opt);
  const auto b = cpu::forward(gf, cam, opt);
  double rgb = 0, depth = 0, alpha = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i)
    rgb = std::max(rgb, std::abs(a.rgb[i] - b.rgb[i]));
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    depth = std::max(depth, std::abs(a.depth[i] - b.depth[i]) / std::max(1.0, a.depth[i]));
    alpha = std::max(alpha, std::abs(a.alpha[i] - b.alpha[i]));
  }
  EXPECT_LT(rgb, 1e-4);
  EXPECT_LT(depth, 1e-4);
  EXPECT_LT(alpha, 1e-4);
  EXPECT_EQ(a.visible, b.visible);
  EXPECT_EQ(a.radius_px, b.radius_px);
}

struct RunResult {
  RenderImages img;
  GaussianGrads grads;
};

RunResult run_float(const map::Gaussians& g, const Camera& cam, const cpu::RasterOptions& opt,
                    const ImageGrads& dL) {
  RunResult r;
  cpu::ForwardState<float> st;
  r.img = cpu::forward(g, cam, opt, &st);
  cpu::backward(g, cam, opt, st, dL, r.grads);
  return r;
}

template <class V>
bool bit_equal(const V& a, const V& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(typename V::value_type)) == 0;
}

void expect_bit_identical(const RunResult& a, const RunResult& b) {
  EXPECT_TRUE(bit_equal(a.img.rgb, b.img.rgb));
  EXPECT_TRUE(bit_equal(a.img.depth, b.img.depth));
  EXPECT_TRUE(bit_equal(a.img.alpha, b.img.alpha));
  EXPECT_TRUE(bit_equal(a.grads.params.means, b.grads.params.means));
  EXPECT_TRUE(bit_equal(a.grads.params.log_scales, b.grads.params.log_scales));
  EXPECT_TRUE(bit_equal(a.grads.params.rotations, b.grads.params.rotations));
  EXPECT_TRUE(bit_equal(a.grads.params.opacity_logits, b.grads.params.opacity_logits));
  EXPECT_TRUE(bit_equal(a.grads.params.sh, b.grads.params.sh));
  EXPECT_TRUE(bit_equal(a.grads.means2d, b.grads.means2d));
}

TEST(RasterizerProperties, DeterministicAcrossRunsAndThreadCounts) {
  const Camera cam = test::make_camera(203, 141);
  test::SceneParams sp;
  sp.n = 3000;
  sp.scale_min = 0.02;
  sp.scale_max = 0.2;
  const map::Gaussians g = test::random_scene(cam, sp, 8).cast<float>();
  const ImageGrads dL = random_image_grads<float>(cam.width, cam.height, 3);
  for (bool det : {false, true}) {
    cpu::RasterOptions opt;
    opt.deterministic = det;
    const RunResult a = run_float(g, cam, opt, dL);
    const RunResult b = run_float(g, cam, opt, dL);
    expect_bit_identical(a, b);
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const RunResult c = run_float(g, cam, opt, dL);
    expect_bit_identical(a, c);
  }
}

// Every float kernel this CPU can run (portable, AVX2, AVX-512) against the double path:
// images, contributor counts and every gradient array, on a dense scene with odd sizes.
TEST(RasterizerProperties, EveryInstructionSetMatchesDouble) {
  const Camera cam = test::make_camera(101, 75);
  test::SceneParams sp;
  sp.n = 900;
  sp.scale_min = 0.03;
  sp.scale_max = 0.3;
  sp.opacity_max = 0.995;
  const auto gd = test::random_scene(cam, sp, 12);
  const map::Gaussians gf = gd.cast<float>();
  cpu::RasterOptions opt;
  opt.background = {0.2, 0.1, 0.3};
  const ImageGradsT<double> dLd = random_image_grads<double>(cam.width, cam.height, 9);
  ImageGrads dLf;
  dLf.rgb.assign(dLd.rgb.begin(), dLd.rgb.end());
  dLf.depth.assign(dLd.depth.begin(), dLd.depth.end());
  dLf.alpha.assign(dLd.alpha.begin(), dLd.alpha.end());
  cpu::ForwardState<double> std_;
  const auto ref = cpu::forward(gd, cam, opt, &std_);
  GaussianGradsT<double> gref;
  cpu::backward(gd, cam, opt, std_, dLd, gref);

  const cpu::SimdLevel before = cpu::simd_level();
  for (const cpu::SimdLevel level : cpu::supported_simd_levels()) {
    SCOPED_TRACE(cpu::simd_level_name(level));
    cpu::set_simd_level(level);
    const RunResult r = run_float(gf, cam, opt, dLf);
    double img = 0;
    for (std::size_t i = 0; i < ref.rgb.size(); ++i)
      img = std::max(img, std::abs(ref.rgb[i] - r.img.rgb[i]));
    for (std::size_t i = 0; i < ref.alpha.size(); ++i) {
      img = std::max(img, std::abs(ref.alpha[i] - r.img.alpha[i]));
      img = std::max(img, std::abs(ref.depth[i] - r.img.depth[i]) / std::max(1.0, ref.depth[i]));
    }
    EXPECT_LT(img, 1e-4);
    std::size_t differ = 0;
    for (std::size_t p = 0; p < ref.contributors.size(); ++p)
      differ += ref.contributors[p] != r.img.contributors[p];
    EXPECT_LE(differ, ref.contributors.size() / 100);
    EXPECT_LT(test::rel_err(r.grads.params.means, gref.params.means), 1e-3);
    EXPECT_LT(test::rel_err(r.grads.params.log_scales, gref.params.log_scales), 1e-3);
    EXPECT_LT(test::rel_err(r.grads.params.rotations, gref.params.rotations), 1e-3);
    EXPECT_LT(test::rel_err(r.grads.params.opacity_logits, gref.params.opacity_logits), 1e-3);
    EXPECT_LT(test::rel_err(r.grads.params.sh, gref.params.sh), 1e-3);
    EXPECT_LT(test::rel_err(r.grads.means2d, gref.means2d), 1e-3);
    // The same buffers reused (as a training loop does) give the same result.
    cpu::ForwardState<float> st;
    cpu::BackwardScratch<float> scratch;
    GaussianGrads again = r.grads;
    for (int k = 0; k < 2; ++k) {
      cpu::forward(gf, cam, opt, &st);
      cpu::backward(gf, cam, opt, st, dLf, again, &scratch);
    }
    EXPECT_TRUE(bit_equal(again.params.sh, r.grads.params.sh));
    EXPECT_TRUE(bit_equal(again.params.means, r.grads.params.means));
  }
  cpu::set_simd_level(before);
}

TEST(RasterizerProperties, VisibleAndRadius) {
  const Camera cam = test::make_camera(64, 48);
  const core::SE3 Twc = cam.T_camera_world.inverse();
  map::GaussiansT<double> g(0);
  const Eigen::Vector4d id(1, 0, 0, 0);
  const double z = 4, s = 0.1;
  g.push_back(Twc * core::Vec3(0, 0, z), Eigen::Vector3d::Constant(std::log(s)), id, 0.0,
              {0.5, 0.5, 0.5});
  g.push_back(Twc * core::Vec3(0, 0, -z), Eigen::Vector3d::Constant(std::log(s)), id, 0.0,
              {0.5, 0.5, 0.5});
  g.push_back(Twc * core::Vec3(5 * z, 0, z), Eigen::Vector3d::Constant(std::log(s)), id, 0.0,
              {0.5, 0.5, 0.5});  // far outside the image
  g.push_back(Twc * core::Vec3(0, 0, 2 * z), Eigen::Vector3d::Constant(std::log(s)), id, -9.0,
              {0.5, 0.5, 0.5});  // on screen but alpha < 1/255 everywhere
  const auto img = cpu::forward(g, cam, cpu::RasterOptions{});
  // Isotropic at the optical axis: Σ2D ≈ diag((fx s/z)², (fy s/z)²) + 0.3.
  const double sy = cam.fy * s / z;
  EXPECT_EQ(img.radius_px[0], std::ceil(3 * std::sqrt(sy * sy + 0.3)));
  EXPECT_EQ(img.visible[0], 1);
  EXPECT_EQ(img.radius_px[1], 0.f);
  EXPECT_EQ(img.visible[1], 0);
  EXPECT_EQ(img.radius_px[2], 0.f);
  EXPECT_EQ(img.visible[2], 0);
  EXPECT_GT(img.radius_px[3], 0.f);
  EXPECT_EQ(img.visible[3], 0);

  // Culled Gaussians get exactly zero gradients.
  cpu::ForwardState<double> st;
  cpu::forward(g, cam, cpu::RasterOptions{}, &st);
  GaussianGradsT<double> grads;
  cpu::backward(g, cam, cpu::RasterOptions{}, st,
                random_image_grads<double>(cam.width, cam.height, 1), grads);
  EXPECT_NE(grads.params.means[0].norm(), 0.0);
  EXPECT_EQ(grads.params.means[1].norm(), 0.0);
  EXPECT_EQ(grads.params.rotations[1].norm(), 0.0);
  EXPECT_EQ(grads.params.sh[1 * 3], 0.0);
}

TEST(RasterizerProperties, EmptySceneAndPartialImageGrads) {
  const Camera cam = test::make_camera(37, 23);
  map::GaussiansT<double> g(3);
  cpu::ForwardState<double> st;
  cpu::forward(g, cam, cpu::RasterOptions{}, &st);
  GaussianGradsT<double> grads;
  cpu::backward(g, cam, cpu::RasterOptions{}, st, ImageGradsT<double>{}, grads);
  EXPECT_EQ(grads.params.size(), 0u);

  test::SceneParams sp;
  const auto g2 = test::random_scene(cam, sp, 6);
  cpu::forward(g2, cam, cpu::RasterOptions{}, &st);
  ImageGradsT<double> only_alpha;
  only_alpha.alpha.assign(37 * 23, 1.0);
  cpu::backward(g2, cam, cpu::RasterOptions{}, st, only_alpha, grads);
  EXPECT_EQ(grads.params.sh[0], 0.0);  // colour does not reach the alpha image
  EXPECT_NE(grads.params.opacity_logits[0], 0.0);
  only_alpha.alpha.pop_back();
  EXPECT_THROW(cpu::backward(g2, cam, cpu::RasterOptions{}, st, only_alpha, grads),
               std::invalid_argument);
}

TEST(RasterizerProperties, ExtremeGaussiansStayFinite) {
  const Camera cam = test::make_camera(37, 23);
  const core::SE3 Twc = cam.T_camera_world.inverse();
  map::GaussiansT<double> g(1);
  const std::vector<double> sh(12, 0.1);
  const Eigen::Vector4d q(1, 0.3, 0, 0);
  g.push_back(Twc * core::Vec3(0, 0, 3), Eigen::Vector3d::Constant(30.0), q, 0.0, sh);  // huge
  g.push_back(Twc * core::Vec3(0.01, 0, cam.near_m * 1.001), Eigen::Vector3d::Constant(-2.0), q,
              0.0, sh);  // at the near plane
  g.push_back(Twc * core::Vec3(1e6, 0, 3), Eigen::Vector3d::Constant(-2.0), q, 0.0, sh);
  g.push_back(Twc * core::Vec3(0, 0, 3), Eigen::Vector3d::Constant(-40.0), q, 0.0, sh);  // tiny
  g.push_back(Twc * core::Vec3(0, 0, 3), Eigen::Vector3d::Constant(-2.0), Eigen::Vector4d::Zero(),
              0.0, sh);  // zero quaternion: culled
  cpu::ForwardState<double> st;
  const auto img = cpu::forward(g, cam, cpu::RasterOptions{}, &st);
  for (double v : img.rgb)
    ASSERT_TRUE(std::isfinite(v));
  for (double v : img.depth)
    ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(img.radius_px[4], 0.f);
  GaussianGradsT<double> grads;
  cpu::backward(g, cam, cpu::RasterOptions{}, st,
                random_image_grads<double>(cam.width, cam.height, 4), grads);
  for (std::size_t i = 0; i < g.size(); ++i)
    if (i != 0) {  // exp(30)-sized scales may legitimately overflow derivatives
      EXPECT_TRUE(grads.params.means[i].allFinite()) << i;
      EXPECT_TRUE(grads.params.log_scales[i].allFinite()) << i;
    }
}

void time_scene(const Camera& cam, const map::Gaussians& g, const char* name) {
  const ImageGrads dL = random_image_grads<float>(cam.width, cam.height, 2);
  cpu::RasterOptions opt;
  cpu::ForwardState<float> st;
  GaussianGrads grads;
  using clock = std::chrono::steady_clock;
  const auto ms = [](clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
  };
  double best_f = 1e9, best_fb = 1e9, best_p = 1e9, best_b = 1e9;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = clock::now();
    const auto img = cpu::forward(g, cam, opt, &st);
    const auto t1 = clock::now();
    cpu::backward(g, cam, opt, st, dL, grads);
    const auto t2 = clock::now();
    cpu::ProjectedT<float> proj;
    cpu::project(g, cam, proj);
    const auto t3 = clock::now();
    cpu::TileBins bins;
    cpu::bin_tiles(proj, cam.width, cam.height, bins);
    best_p = std::min(best_p, ms(t3 - t2));
    best_b = std::min(best_b, ms(clock::now() - t3));
    best_f = std::min(best_f, ms(t1 - t0));
    best_fb = std::min(best_fb, ms(t2 - t0));
    if (rep == 0) {
      double contrib = 0;
      for (auto c : img.contributors)
        contrib += c;
      std::printf("  entries %zu, mean contributors/pixel %.1f\n", st.bins.num_entries(),
                  contrib / img.contributors.size());
    }
  }
  std::printf("  %s, %zu Gaussians 640x512 float: forward %.1f ms, forward+backward %.1f ms\n",
              name, g.size(), best_f, best_fb);
  std::printf("  (of which projection %.1f ms, binning %.1f ms)\n", best_p, best_b);
  // One thread, CPU time of this thread: insensitive to other load on a shared machine.
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const auto cpu_ms = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  };
  double f1 = 1e9, b1 = 1e9;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = cpu_ms();
    cpu::forward(g, cam, opt, &st);
    const double t1 = cpu_ms();
    cpu::backward(g, cam, opt, st, dL, grads);
    f1 = std::min(f1, t1 - t0);
    b1 = std::min(b1, cpu_ms() - t1);
  }
  std::printf("  1 thread CPU time: forward %.1f ms, backward %.1f ms\n", f1, b1);
}

// Volumetric clutter: random Gaussians filling the frustum, no surface to stop at.
TEST(RasterizerProperties, DISABLED_TimingRandom100k) {
  const Camera cam = test::make_camera(640, 512, 600);
  test::SceneParams sp;
  sp.n = 100000;
  sp.z_min = 2;
  sp.z_max = 10;
  sp.xy_spread = 0.55;
  sp.scale_min = 0.01;
  sp.scale_max = 0.05;
  sp.opacity_min = 0.1;
  sp.opacity_max = 0.9;
  time_scene(cam, test::random_scene(cam, sp, 1).cast<float>(), "random volume");
}

// Closer to a trained map: flat Gaussians on a few surfaces at different depths, so
// compositing stops early behind the front surface.
TEST(RasterizerProperties, DISABLED_TimingSurfaces300k) {
  const Camera cam = test::make_camera(640, 512, 600);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(0, 1);
  map::Gaussians g(3);
  const core::SE3 Twc = cam.T_camera_world.inverse();
  std::vector<float> sh(g.sh_coeffs() * 3);
  for (int i = 0; i < 300000; ++i) {
    const int layer = i % 3;
    const double z = 3.0 + 2.0 * layer + 0.05 * U(rng);
    const core::Vec3 pc((U(rng) - 0.5) * 1.2 * z, (U(rng) - 0.5) * 0.95 * z, z);
    const float s = 0.004f * static_cast<float>(z);
    for (auto& v : sh)
      v = 0.2f * (U(rng) - 0.5f);
    sh[0] = U(rng);
    g.push_back((Twc * pc).cast<float>(),
                Eigen::Vector3f(std::log(s), std::log(s), std::log(0.1f * s)),
                Eigen::Vector4f(1, 0.1f * U(rng), 0.1f * U(rng), 0), 1.5f + U(rng), sh);
  }
  time_scene(cam, g, "3 surfaces");
}

}  // namespace
}  // namespace rmgs::render
