// Finite-difference checks (double precision) of the rasterizer's backward pass.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>

#include "render/cpu/rasterizer.hpp"
#include "test_rasterizer_scenes.hpp"

namespace rmgs::render {
namespace {

using cpu::RasterOptions;
using G = map::GaussiansT<double>;

// L = Σ w · image over the rgb, depth and alpha images, with fixed random weights.
struct LinearLoss {
  ImageGradsT<double> w;
  LinearLoss(int width, int height, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(-1, 1);
    const std::size_t n = std::size_t(width) * height;
    for (std::size_t i = 0; i < 3 * n; ++i)
      w.rgb.push_back(U(rng));
    for (std::size_t i = 0; i < n; ++i)
      w.depth.push_back(0.3 * U(rng));
    for (std::size_t i = 0; i < n; ++i)
      w.alpha.push_back(U(rng));
  }
  double operator()(const RenderImagesT<double>& img) const {
    double l = 0;
    for (std::size_t i = 0; i < w.rgb.size(); ++i)
      l += w.rgb[i] * img.rgb[i];
    for (std::size_t i = 0; i < w.depth.size(); ++i)
      l += w.depth[i] * img.depth[i];
    for (std::size_t i = 0; i < w.alpha.size(); ++i)
      l += w.alpha[i] * img.alpha[i];
    return l;
  }
};

// Aggregate relative error ||analytic - fd|| / ||fd|| over the entries of one type.
struct ErrorNorm {
  double diff2 = 0, fd2 = 0, an2 = 0;
  void add(double analytic, double fd) {
    diff2 += (analytic - fd) * (analytic - fd);
    fd2 += fd * fd;
    an2 += analytic * analytic;
  }
  double relative() const { return std::sqrt(diff2) / std::max(std::sqrt(fd2), 1e-12); }
};

constexpr double kH = 1e-6;

double central_difference(double& x, const std::function<double()>& f) {
  const double x0 = x;
  x = x0 + kH;
  const double lp = f();
  x = x0 - kH;
  const double lm = f();
  x = x0;
  return (lp - lm) / (2 * kH);
}

void check_parameter_gradients(int width, int height, unsigned seed, int n,
                               std::array<double, 3> background) {
  const Camera cam = test::make_camera(width, height);
  test::SceneParams sp;
  sp.n = n;
  G g = test::random_scene(cam, sp, seed);
  RasterOptions opt;
  opt.background = background;
  const LinearLoss loss(width, height, seed + 100);

  cpu::ForwardState<double> state;
  const auto img = cpu::forward(g, cam, opt, &state);
  GaussianGradsT<double> grads;
  cpu::backward(g, cam, opt, state, loss.w, grads);
  ASSERT_EQ(grads.params.size(), g.size());

  const auto L = [&] { return loss(cpu::forward(g, cam, opt)); };
  ErrorNorm e_mean, e_scale, e_rot, e_opacity, e_sh;
  int visible = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    visible += img.visible[i];
    for (int k = 0; k < 3; ++k) {
      e_mean.add(grads.params.means[i][k], central_difference(g.means[i][k], L));
      e_scale.add(grads.params.log_scales[i][k], central_difference(g.log_scales[i][k], L));
    }
    for (int k = 0; k < 4; ++k)
      e_rot.add(grads.params.rotations[i][k], central_difference(g.rotations[i][k], L));
    e_opacity.add(grads.params.opacity_logits[i], central_difference(g.opacity_logits[i], L));
    for (int k = 0; k < g.sh_coeffs() * 3; ++k)
      e_sh.add(grads.params.sh_of(i)[k], central_difference(g.sh_of(i)[k], L));
  }
  EXPECT_GT(visible, n / 2);
  std::printf(
      "  rel. errors: means %.2e scales %.2e rot %.2e opacity %.2e sh %.2e (|g_mean| %.2e)\n",
      e_mean.relative(), e_scale.relative(), e_rot.relative(), e_opacity.relative(),
      e_sh.relative(), std::sqrt(e_mean.fd2));
  EXPECT_GT(e_mean.fd2, 0);
  EXPECT_LT(e_mean.relative(), 1e-3) << "means";
  EXPECT_LT(e_scale.relative(), 1e-3) << "log_scales";
  EXPECT_LT(e_rot.relative(), 1e-3) << "rotations";
  EXPECT_LT(e_opacity.relative(), 1e-3) << "opacity_logits";
  EXPECT_LT(e_sh.relative(), 1e-3) << "sh";
}

TEST(RasterizerGradients, ParametersMatchFiniteDifferences) {
  check_parameter_gradients(40, 30, 1, 12, {0, 0, 0});
}

TEST(RasterizerGradients, ParametersWithBackgroundOddSize) {
  check_parameter_gradients(37, 23, 7, 20, {0.2, 0.5, 0.9});
}

TEST(RasterizerGradients, ParametersOtherSeeds) {
  for (unsigned seed : {11u, 12u, 13u})
    check_parameter_gradients(32, 24, seed, 8, {0.1, 0, 0});
}

// Screen-space gradients (2D means, conics, opacities, colours, depths) through the
// compositing stage alone: perturb the projected quantities and re-rasterize.
TEST(RasterizerGradients, ScreenSpaceMatchFiniteDifferences) {
  const Camera cam = test::make_camera(40, 30);
  test::SceneParams sp;
  sp.n = 15;
  const G g = test::random_scene(cam, sp, 3);
  RasterOptions opt;
  opt.background = {0.3, 0.2, 0.1};
  const LinearLoss loss(40, 30, 5);
  cpu::ForwardState<double> state;
  cpu::forward(g, cam, opt, &state);
  cpu::ScreenGradsT<double> sg;
  cpu::rasterize_backward(cam, opt, state, loss.w, sg);
  GaussianGradsT<double> grads;
  cpu::backward(g, cam, opt, state, loss.w, grads);

  cpu::ProjectedT<double> proj = state.proj;
  const auto L = [&] { return loss(cpu::rasterize_projected(proj, cam, opt)); };
  ErrorNorm e_m2d, e_conic, e_opacity, e_color, e_depth;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (proj.radii[i] == 0) continue;
    for (int k = 0; k < 2; ++k) {
      e_m2d.add(sg.means2d[i][k], central_difference(proj.means2d[i][k], L));
      EXPECT_EQ(grads.means2d[i][k], sg.means2d[i][k]);
    }
    for (int k = 0; k < 3; ++k) {
      e_conic.add(sg.conics[i][k], central_difference(proj.conics[i][k], L));
      e_color.add(sg.colors[i][k], central_difference(proj.colors[i][k], L));
    }
    e_opacity.add(sg.opacities[i], central_difference(proj.opacities[i], L));
    e_depth.add(sg.depths[i], central_difference(proj.depths[i], L));
  }
  EXPECT_GT(e_m2d.fd2, 0);
  std::printf("  rel. errors: means2d %.2e conics %.2e opacity %.2e color %.2e depth %.2e\n",
              e_m2d.relative(), e_conic.relative(), e_opacity.relative(), e_color.relative(),
              e_depth.relative());
  EXPECT_LT(e_m2d.relative(), 1e-3) << "means2d";
  EXPECT_LT(e_conic.relative(), 1e-3) << "conics";
  EXPECT_LT(e_opacity.relative(), 1e-3) << "opacities";
  EXPECT_LT(e_color.relative(), 1e-3) << "colors";
  EXPECT_LT(e_depth.relative(), 1e-3) << "depths";
}

// A Gaussian straddling the x/z clamp of the EWA Jacobian (outside 1.3 tan(fov/2) but
// large enough to reach the image) still gets exact gradients.
TEST(RasterizerGradients, ClampedJacobianOffScreenMean) {
  const Camera cam = test::make_camera(40, 30);
  G g(1);
  const core::SE3 Twc = cam.T_camera_world.inverse();
  // x/z = 0.8 > 1.3 * 0.5 * 40 / 40 = 0.65; scale large enough to cover the image edge.
  g.push_back(Twc * core::Vec3(0.8 * 3, 0.1, 3),
              Eigen::Vector3d(std::log(0.8), std::log(0.5), std::log(0.3)),
              Eigen::Vector4d(0.9, 0.2, -0.1, 0.3), 0.0,
              {0.5, 0.2, 0.1, 0.05, -0.05, 0.1, 0.02, 0.03, -0.04, 0.01, 0.02, 0.03});
  RasterOptions opt;
  const LinearLoss loss(40, 30, 9);
  cpu::ForwardState<double> state;
  const auto img = cpu::forward(g, cam, opt, &state);
  ASSERT_EQ(img.visible[0], 1);
  GaussianGradsT<double> grads;
  cpu::backward(g, cam, opt, state, loss.w, grads);
  const auto L = [&] { return loss(cpu::forward(g, cam, opt)); };
  ErrorNorm e_mean, e_scale;
  for (int k = 0; k < 3; ++k) {
    e_mean.add(grads.params.means[0][k], central_difference(g.means[0][k], L));
    e_scale.add(grads.params.log_scales[0][k], central_difference(g.log_scales[0][k], L));
  }
  std::printf("  rel. errors: means %.2e scales %.2e (|g_mean| %.2e)\n", e_mean.relative(),
              e_scale.relative(), std::sqrt(e_mean.fd2));
  EXPECT_LT(e_mean.relative(), 1e-3);
  EXPECT_LT(e_scale.relative(), 1e-3);
}

}  // namespace
}  // namespace rmgs::render
