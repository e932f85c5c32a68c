// The tiled rasterizer against a brute-force per-pixel reference written independently here:
// every pixel loops over all Gaussians, sorts them by depth and composites with the same
// rules (3DGS: 3-sigma screen box quantized to 16x16 tiles, alpha thresholds, early stop).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "render/cpu/rasterizer.hpp"
#include "test_rasterizer_scenes.hpp"

namespace rmgs::render {
namespace {

using G = map::GaussiansT<double>;

struct RefSplat {
  bool ok = false;
  double u = 0, v = 0, z = 0, o = 0;
  Eigen::Matrix2d conic;
  Eigen::Vector3d color;
  int radius = 0;
  int tx0 = 0, tx1 = -1, ty0 = 0, ty1 = -1;  // inclusive tile range, unclamped
};

// SH colour in the form of the 3DGS computeColorFromSH.
Eigen::Vector3d ref_color(const G& g, std::size_t i, const Eigen::Vector3d& dir) {
  const double C0 = 0.28209479177387814, C1 = 0.4886025119029199;
  const double C2[] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005,
                       -1.0925484305920792, 0.5462742152960396};
  const double C3[] = {-0.5900435899266435, 2.890611442640554,   -0.4570457994644658,
                       0.3731763325901154,  -0.4570457994644658, 1.445305721320277,
                       -0.5900435899266435};
  const auto sh = [&](int k) {
    const double* s = g.sh_of(i) + 3 * k;
    return Eigen::Vector3d(s[0], s[1], s[2]);
  };
  Eigen::Vector3d r = C0 * sh(0);
  const double x = dir.x(), y = dir.y(), z = dir.z();
  if (g.sh_degree > 0) r += -C1 * y * sh(1) + C1 * z * sh(2) - C1 * x * sh(3);
  if (g.sh_degree > 1) {
    const double xx = x * x, yy = y * y, zz = z * z;
    r += C2[0] * x * y * sh(4) + C2[1] * y * z * sh(5) + C2[2] * (2 * zz - xx - yy) * sh(6) +
         C2[3] * x * z * sh(7) + C2[4] * (xx - yy) * sh(8);
    if (g.sh_degree > 2)
      r += C3[0] * y * (3 * xx - yy) * sh(9) + C3[1] * x * y * z * sh(10) +
           C3[2] * y * (4 * zz - xx - yy) * sh(11) +
           C3[3] * z * (2 * zz - 3 * xx - 3 * yy) * sh(12) +
           C3[4] * x * (4 * zz - xx - yy) * sh(13) + C3[5] * z * (xx - yy) * sh(14) +
           C3[6] * x * (xx - 3 * yy) * sh(15);
  }
  return (r.array() + 0.5).max(0.0).matrix();
}

RefSplat ref_project(const G& g, std::size_t i, const Camera& cam) {
  RefSplat s;
  const Eigen::Matrix3d W = cam.T_camera_world.rotation().matrix();
  const Eigen::Vector3d p = cam.T_camera_world * g.means[i];
  if (p.z() < cam.near_m || p.z() > cam.far_m) return s;
  const auto& q4 = g.rotations[i];
  const Eigen::Matrix3d R = Eigen::Quaterniond(q4[0], q4[1], q4[2], q4[3]).normalized().matrix();
  const Eigen::Matrix3d S = g.log_scales[i].array().exp().matrix().asDiagonal();
  const Eigen::Matrix3d cov_c = W * R * S * S.transpose() * R.transpose() * W.transpose();
  const double lx = 1.3 * 0.5 * cam.width / cam.fx, ly = 1.3 * 0.5 * cam.height / cam.fy;
  const double tx = std::clamp(p.x() / p.z(), -lx, lx) * p.z();
  const double ty = std::clamp(p.y() / p.z(), -ly, ly) * p.z();
  Eigen::Matrix<double, 2, 3> J;
  J << cam.fx / p.z(), 0, -cam.fx * tx / (p.z() * p.z()), 0, cam.fy / p.z(),
      -cam.fy * ty / (p.z() * p.z());
  const Eigen::Matrix2d cov2 = J * cov_c * J.transpose() + 0.3 * Eigen::Matrix2d::Identity();
  const double det = cov2.determinant();
  if (det <= 0) return s;
  const double mid = 0.5 * cov2.trace();
  s.radius =
      static_cast<int>(std::ceil(3 * std::sqrt(mid + std::sqrt(std::max(0.1, mid * mid - det)))));
  s.u = cam.fx * p.x() / p.z() + cam.cx;
  s.v = cam.fy * p.y() / p.z() + cam.cy;
  s.tx0 = static_cast<int>(std::floor((s.u - s.radius) / 16));
  s.tx1 = static_cast<int>(std::floor((s.u + s.radius) / 16));
  s.ty0 = static_cast<int>(std::floor((s.v - s.radius) / 16));
  s.ty1 = static_cast<int>(std::floor((s.v + s.radius) / 16));
  const int ntx = (cam.width + 15) / 16, nty = (cam.height + 15) / 16;
  if (s.tx1 < 0 || s.ty1 < 0 || s.tx0 >= ntx || s.ty0 >= nty) {
    s.radius = 0;  // touches no tile: culled
    return s;
  }
  s.ok = true;
  s.conic = cov2.inverse();
  s.z = p.z();
  s.o = 1 / (1 + std::exp(-g.opacity_logits[i]));
  const Eigen::Vector3d centre = cam.T_camera_world.inverse().translation();
  s.color = ref_color(g, i, (g.means[i] - centre).normalized());
  return s;
}

RenderImagesT<double> ref_render(const G& g, const Camera& cam, const std::array<double, 3>& bg) {
  std::vector<RefSplat> splats;
  for (std::size_t i = 0; i < g.size(); ++i)
    splats.push_back(ref_project(g, i, cam));
  RenderImagesT<double> img;
  const int W = cam.width, H = cam.height;
  img.rgb.assign(3 * W * H, 0);
  img.depth.assign(W * H, 0);
  img.alpha.assign(W * H, 0);
  img.contributors.assign(W * H, 0);
  img.visible.assign(g.size(), 0);
  for (const auto& s : splats)
    img.radius_px.push_back(static_cast<float>(s.radius));
  for (int py = 0; py < H; ++py)
    for (int px = 0; px < W; ++px) {
      std::vector<std::size_t> order;
      for (std::size_t i = 0; i < g.size(); ++i) {
        const RefSplat& s = splats[i];
        if (s.ok && px / 16 >= s.tx0 && px / 16 <= s.tx1 && py / 16 >= s.ty0 && py / 16 <= s.ty1)
          order.push_back(i);
      }
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t a, std::size_t b) { return splats[a].z < splats[b].z; });
      double T = 1;
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      double d = 0;
      const std::size_t p = std::size_t(py) * W + px;
      for (std::size_t i : order) {
        const RefSplat& s = splats[i];
        const Eigen::Vector2d delta(s.u - px, s.v - py);
        const double power = -0.5 * delta.dot(s.conic * delta);
        if (power > 0) continue;
        const double alpha = std::min(0.99, s.o * std::exp(power));
        if (alpha < 1.0 / 255) continue;
        if (T * (1 - alpha) < 1e-4) break;
        c += s.color * alpha * T;
        d += s.z * alpha * T;
        T *= 1 - alpha;
        img.contributors[p]++;
        img.visible[i] = 1;
      }
      for (int k = 0; k < 3; ++k)
        img.rgb[3 * p + k] = c[k] + T * bg[k];
      img.depth[p] = d;
      img.alpha[p] = 1 - T;
    }
  return img;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

void expect_matches_reference(const G& g, const Camera& cam, std::array<double, 3> bg) {
  cpu::RasterOptions opt;
  opt.background = bg;
  const auto img = cpu::forward(g, cam, opt);
  const auto ref = ref_render(g, cam, bg);
  ASSERT_EQ(img.width, cam.width);
  ASSERT_EQ(img.height, cam.height);
  EXPECT_LT(max_abs_diff(img.rgb, ref.rgb), 1e-6);
  EXPECT_LT(max_abs_diff(img.depth, ref.depth), 1e-6);
  EXPECT_LT(max_abs_diff(img.alpha, ref.alpha), 1e-6);
  EXPECT_EQ(img.contributors, ref.contributors);
  EXPECT_EQ(img.visible, ref.visible);
  EXPECT_EQ(img.radius_px, ref.radius_px);
}

TEST(RasterizerReference, RandomScenes) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const Camera cam = test::make_camera(37, 23);
    test::SceneParams sp;
    sp.n = 40;
    sp.xy_spread = 0.8;  // some beyond the image, some only partly on it
    sp.opacity_max = 0.995;
    sp.scale_max = 0.6;
    expect_matches_reference(test::random_scene(cam, sp, seed), cam, {0.1, 0.4, 0.7});
  }
}

TEST(RasterizerReference, DenseOpaqueSceneStopsEarly) {
  const Camera cam = test::make_camera(50, 34);
  test::SceneParams sp;
  sp.n = 120;
  sp.opacity_min = 0.9;
  sp.opacity_max = 0.999;  // exercises the 0.99 alpha clamp and the 1e-4 stop
  sp.scale_min = 0.3;
  sp.scale_max = 0.8;
  sp.sh_degree = 2;
  const G g = test::random_scene(cam, sp, 21);
  expect_matches_reference(g, cam, {0, 0, 0});
  const auto img = cpu::forward(g, cam, cpu::RasterOptions{});
  EXPECT_GT(*std::max_element(img.alpha.begin(), img.alpha.end()), 0.999);  // stopped early
}

TEST(RasterizerReference, BehindCameraAndTileBorders) {
  const Camera cam = test::make_camera(37, 23);
  test::SceneParams sp;
  sp.n = 10;
  G g = test::random_scene(cam, sp, 5);
  const core::SE3 Twc = cam.T_camera_world.inverse();
  const std::vector<double> sh(g.sh_coeffs() * 3, 0.3);
  // Behind the camera, large, opaque, and would project into the image if not culled.
  g.push_back(Twc * core::Vec3(0.1, 0.1, -2), Eigen::Vector3d::Constant(std::log(1.0)),
              Eigen::Vector4d(1, 0, 0, 0), 3.0, sh);
  // Centred on the tile corner at pixel (16, 16), so it straddles four tiles.
  const double z = 3;
  g.push_back(Twc * core::Vec3((16 - cam.cx) / cam.fx * z, (16 - cam.cy) / cam.fy * z, z),
              Eigen::Vector3d::Constant(std::log(0.15)), Eigen::Vector4d(1, 0.2, 0, 0), 1.0, sh);
  // Between near and the camera.
  g.push_back(Twc * core::Vec3(0, 0, 0.1), Eigen::Vector3d::Constant(std::log(0.05)),
              Eigen::Vector4d(1, 0, 0, 0), 3.0, sh);
  expect_matches_reference(g, cam, {0.2, 0.2, 0.2});
  const auto img = cpu::forward(g, cam, cpu::RasterOptions{});
  EXPECT_EQ(img.visible[10], 0);
  EXPECT_EQ(img.radius_px[10], 0.f);
  EXPECT_EQ(img.visible[11], 1);
  EXPECT_EQ(img.visible[12], 0);
}

TEST(RasterizerReference, EmptyAndSingle) {
  const Camera cam = test::make_camera(37, 23);
  G none(3);
  expect_matches_reference(none, cam, {0.25, 0.5, 0.75});
  const auto img = cpu::forward(none, cam, cpu::RasterOptions{{0.25, 0.5, 0.75}, false});
  EXPECT_DOUBLE_EQ(img.rgb[5], 0.75);
  EXPECT_EQ(img.alpha[0], 0.0);
  test::SceneParams sp;
  sp.n = 1;
  sp.xy_spread = 0.05;
  expect_matches_reference(test::random_scene(cam, sp, 2), cam, {0, 0, 0});
  sp.sh_degree = 0;
  expect_matches_reference(test::random_scene(cam, sp, 3), cam, {0, 0, 0});
  sp.sh_degree = 1;
  expect_matches_reference(test::random_scene(cam, sp, 4), cam, {0, 0, 0});
}

}  // namespace
}  // namespace rmgs::render
