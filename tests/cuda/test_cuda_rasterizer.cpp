// The CUDA rasterizer against the CPU reference backend on random scenes: images,
// per-Gaussian outputs, gradients of every parameter type; odd sizes; zero Gaussians.
// Every test skips without a usable GPU.
#include <gtest/gtest.h>

#include <random>

#include "cuda_test_util.hpp"

namespace rmgs::cuda::test {
namespace {

render::GaussianGrads grads_of(render::Backend& b, const render::Camera& cam,
                               const render::ImageGrads& dL, render::RenderImages* images) {
  render::GaussianGrads out;
  b.render_gradients(cam, dL, out, images);
  return out;
}

struct Case {
  int width, height, n, sh_degree;
  unsigned seed;
};

// Sizes that are not multiples of 16 included; SH degrees 0..3.
const Case kCases[] = {{64, 48, 40, 3, 1}, {61, 37, 60, 2, 2}, {160, 120, 400, 3, 3},
                       {33, 17, 25, 1, 4}, {1, 1, 5, 0, 5},    {203, 131, 1500, 3, 6}};

void expect_images_match(const render::RenderImages& gpu, const render::RenderImages& cpu,
                         const std::string& what) {
  ASSERT_EQ(gpu.width, cpu.width) << what;
  ASSERT_EQ(gpu.height, cpu.height) << what;
  EXPECT_LT(mean_abs_diff(gpu.rgb, cpu.rgb), 1e-4) << what;
  EXPECT_LT(mean_abs_diff(gpu.alpha, cpu.alpha), 1e-4) << what;
  // Depth is in metres (scenes 2..6 m): the same 1e-4 relative to the depth scale.
  EXPECT_LT(mean_abs_diff(gpu.depth, cpu.depth), 6e-4) << what;
  ASSERT_EQ(gpu.contributors.size(), cpu.contributors.size()) << what;
  std::size_t differ = 0;
  for (std::size_t p = 0; p < gpu.contributors.size(); ++p)
    differ += gpu.contributors[p] != cpu.contributors[p];
  // Rounding may flip a threshold (1/255, 1e-4) at a handful of pixels, never more.
  EXPECT_LE(differ, 2 + gpu.contributors.size() / 100) << what << ": contributor counts";
  ASSERT_EQ(gpu.visible.size(), cpu.visible.size()) << what;
  ASSERT_EQ(gpu.radius_px.size(), cpu.radius_px.size()) << what;
  std::size_t vis_differ = 0, rad_differ = 0;
  for (std::size_t i = 0; i < gpu.visible.size(); ++i) {
    vis_differ += gpu.visible[i] != cpu.visible[i];
    rad_differ += gpu.radius_px[i] != cpu.radius_px[i];
  }
  EXPECT_LE(vis_differ, 1 + gpu.visible.size() / 100) << what << ": visible flags";
  EXPECT_LE(rad_differ, 1 + gpu.radius_px.size() / 100) << what << ": radii";
}

TEST(CudaRasterizer, RenderMatchesCpu) {
  RMGS_REQUIRE_GPU();
  for (const Case& c : kCases) {
    const render::Camera cam = render::test::make_camera(c.width, c.height);
    const map::Gaussians g = scene(cam, c.n, c.sh_degree, c.seed);
    render::BackendConfig cfg;
    cfg.training.background = {0.1, 0.3, 0.7};  // exercises the background term
    auto gpu = make("cuda", cfg), cpu = make("cpu", cfg);
    gpu->add(g, 0);
    cpu->add(g, 0);
    const std::string what =
        std::to_string(c.width) + "x" + std::to_string(c.height) + " n=" + std::to_string(c.n);
    const render::RenderImages a = gpu->render(cam), b = cpu->render(cam);
    expect_images_match(a, b, what);
    std::size_t visible = 0;
    for (auto v : b.visible)
      visible += v;
    if (c.width > 1) {
      EXPECT_GT(visible, 0u) << what << ": the scene must be seen";
    }
    // A second render from the same state is the same (buffers reused correctly).
    expect_images_match(gpu->render(cam), b, what + " (second render)");
  }
}

TEST(CudaRasterizer, GradientsMatchCpu) {
  RMGS_REQUIRE_GPU();
  for (const Case& c : kCases) {
    if (c.width * c.height < 100) continue;  // too few pixels for stable norms
    const render::Camera cam = render::test::make_camera(c.width, c.height);
    const map::Gaussians g = scene(cam, c.n, c.sh_degree, c.seed + 100);
    render::BackendConfig cfg;
    cfg.training.background = {0.2, 0.1, 0.4};
    auto gpu = make("cuda", cfg), cpu = make("cpu", cfg);
    gpu->add(g, 0);
    cpu->add(g, 0);
    const render::ImageGrads dL = random_image_grads(c.width, c.height, c.seed);
    render::RenderImages ia, ib;
    const render::GaussianGrads a = grads_of(*gpu, cam, dL, &ia);
    const render::GaussianGrads b = grads_of(*cpu, cam, dL, &ib);
    const std::string what = std::to_string(c.width) + "x" + std::to_string(c.height);
    expect_images_match(ia, ib, what + " (forward of render_gradients)");
    EXPECT_EQ(a.params.sh_degree, b.params.sh_degree);
    EXPECT_LT(rel_err(a.params.means, b.params.means), 1e-3) << what << " means";
    EXPECT_LT(rel_err(a.params.log_scales, b.params.log_scales), 1e-3) << what << " log_scales";
    EXPECT_LT(rel_err(a.params.rotations, b.params.rotations), 1e-3) << what << " rotations";
    EXPECT_LT(rel_err(a.params.opacity_logits, b.params.opacity_logits), 1e-3)
        << what << " opacity";
    EXPECT_LT(rel_err(a.params.sh, b.params.sh), 1e-3) << what << " sh";
    EXPECT_LT(rel_err(a.means2d, b.means2d), 1e-3) << what << " means2d";

    // Only one image's gradient given (the others empty): the same agreement.
    render::ImageGrads only_rgb;
    only_rgb.rgb = dL.rgb;
    const render::GaussianGrads c1 = grads_of(*gpu, cam, only_rgb, nullptr);
    const render::GaussianGrads c2 = grads_of(*cpu, cam, only_rgb, nullptr);
    EXPECT_LT(rel_err(c1.params.means, c2.params.means), 1e-3) << what << " rgb-only means";
    EXPECT_LT(rel_err(c1.params.sh, c2.params.sh), 1e-3) << what << " rgb-only sh";
  }
}

// Nearly opaque, thin and needle-like Gaussians, many layers deep: the alpha clamp at 0.99
// (flat in opacity and falloff), pixels that stop at T < 1e-4 (the backward starts from
// each pixel's last used entry), and conics of 100:1 aspect.
TEST(CudaRasterizer, OpaqueThinLayersMatchCpu) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam = render::test::make_camera(96, 80);
  render::test::SceneParams sp;
  sp.n = 900;
  sp.sh_degree = 2;
  sp.scale_min = 0.004;
  sp.scale_max = 0.4;
  sp.opacity_min = 0.9;
  sp.opacity_max = 0.9995;
  const map::Gaussians g = render::test::random_scene(cam, sp, 12).cast<float>();
  auto gpu = make("cuda"), cpu = make("cpu");
  gpu->add(g, 0);
  cpu->add(g, 0);
  const render::ImageGrads dL = random_image_grads(96, 80, 13);
  render::RenderImages ia, ib;
  const render::GaussianGrads a = grads_of(*gpu, cam, dL, &ia);
  const render::GaussianGrads b = grads_of(*cpu, cam, dL, &ib);
  expect_images_match(ia, ib, "opaque thin layers");
  std::size_t stopped = 0;  // pixels that ended on the transmittance threshold
  for (float al : ib.alpha)
    stopped += al > 0.999f;
  EXPECT_GT(stopped, ib.alpha.size() / 4) << "the scene must be opaque";
  EXPECT_LT(rel_err(a.params.means, b.params.means), 1e-3) << "means";
  EXPECT_LT(rel_err(a.params.log_scales, b.params.log_scales), 1e-3) << "log_scales";
  EXPECT_LT(rel_err(a.params.rotations, b.params.rotations), 1e-3) << "rotations";
  EXPECT_LT(rel_err(a.params.opacity_logits, b.params.opacity_logits), 1e-3) << "opacity";
  EXPECT_LT(rel_err(a.params.sh, b.params.sh), 1e-3) << "sh";
  EXPECT_LT(rel_err(a.means2d, b.means2d), 1e-3) << "means2d";
}

TEST(CudaRasterizer, DeterministicModeIsBitReproducibleAndMatchesCpu) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam = render::test::make_camera(150, 110);
  const map::Gaussians g = scene(cam, 800, 3, 77);
  render::BackendConfig cfg;
  cfg.deterministic = true;
  auto gpu = make("cuda", cfg), cpu = make("cpu", cfg);
  gpu->add(g, 0);
  cpu->add(g, 0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(-1.f, 1.f);
  render::ImageGrads dL;
  dL.rgb.resize(3 * 150 * 110);
  dL.alpha.resize(150 * 110);
  for (auto& v : dL.rgb)
    v = U(rng);
  for (auto& v : dL.alpha)
    v = U(rng);
  const render::GaussianGrads a = grads_of(*gpu, cam, dL, nullptr);
  const render::GaussianGrads b = grads_of(*gpu, cam, dL, nullptr);
  EXPECT_EQ(a.params.means, b.params.means);
  EXPECT_EQ(a.params.rotations, b.params.rotations);
  EXPECT_EQ(a.params.opacity_logits, b.params.opacity_logits);
  EXPECT_EQ(a.params.sh, b.params.sh);
  EXPECT_EQ(a.means2d, b.means2d);
  const render::GaussianGrads c = grads_of(*cpu, cam, dL, nullptr);
  EXPECT_LT(rel_err(a.params.means, c.params.means), 1e-3);
  EXPECT_LT(rel_err(a.params.log_scales, c.params.log_scales), 1e-3);
  EXPECT_LT(rel_err(a.params.rotations, c.params.rotations), 1e-3);
  EXPECT_LT(rel_err(a.params.opacity_logits, c.params.opacity_logits), 1e-3);
  EXPECT_LT(rel_err(a.params.sh, c.params.sh), 1e-3);
  EXPECT_LT(rel_err(a.means2d, c.means2d), 1e-3);
}

TEST(CudaRasterizer, RejectsMismatchedImageGradients) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam = render::test::make_camera(40, 30);
  auto gpu = make("cuda");
  gpu->add(scene(cam, 10, 1, 7), 0);
  render::ImageGrads dL;
  dL.rgb.resize(5);
  EXPECT_THROW(grads_of(*gpu, cam, dL, nullptr), std::invalid_argument);
}

TEST(CudaRasterizer, ZeroGaussiansRenderTheBackground) {
  RMGS_REQUIRE_GPU();
  render::BackendConfig cfg;
  cfg.training.background = {0.25, 0.5, 0.75};
  auto gpu = make("cuda", cfg);
  EXPECT_EQ(gpu->size(), 0u);
  for (const auto& [w, h] : {std::pair{31, 17}, std::pair{16, 16}, std::pair{1, 1}}) {
    const render::Camera cam = render::test::make_camera(w, h);
    const render::RenderImages img = gpu->render(cam);
    ASSERT_EQ(img.rgb.size(), std::size_t(3 * w * h));
    for (std::size_t p = 0; p < std::size_t(w * h); ++p) {
      EXPECT_FLOAT_EQ(img.rgb[3 * p], 0.25f);
      EXPECT_FLOAT_EQ(img.rgb[3 * p + 2], 0.75f);
      EXPECT_EQ(img.alpha[p], 0.f);
      EXPECT_EQ(img.depth[p], 0.f);
      EXPECT_EQ(img.contributors[p], 0u);
    }
    EXPECT_TRUE(img.visible.empty());
    render::ImageGrads dL;
    dL.rgb.assign(3 * w * h, 1.f);
    const render::GaussianGrads g = grads_of(*gpu, cam, dL, nullptr);
    EXPECT_EQ(g.params.size(), 0u);
    EXPECT_TRUE(g.means2d.empty());
  }
  EXPECT_EQ(gpu->snapshot().size(), 0u);
  EXPECT_TRUE(gpu->segment_ids().empty());
}

TEST(CudaRasterizer, EverythingCulledRendersTheBackground) {
  RMGS_REQUIRE_GPU();
  render::Camera cam = render::test::make_camera(50, 40);
  map::Gaussians g = scene(cam, 30, 2, 9);
  // Move the camera far behind: every Gaussian is behind it or beyond the far plane.
  auto gpu = make("cuda"), cpu = make("cpu");
  gpu->add(g, 0);
  cpu->add(g, 0);
  cam.far_m = 0.5;
  const render::RenderImages a = gpu->render(cam), b = cpu->render(cam);
  expect_images_match(a, b, "all culled");
  for (float r : a.radius_px)
    EXPECT_EQ(r, 0.f);
  for (float al : a.alpha)
    EXPECT_EQ(al, 0.f);
}

}  // namespace
}  // namespace rmgs::cuda::test
