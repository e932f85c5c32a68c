// The projection and its backward under every instruction set this CPU can run (portable,
// AVX2, AVX-512) against the double path, field by field, and for the backward one kind
// of screen-space gradient at a time, so a small term (the view direction's share of the
// mean gradient, say) cannot hide behind a large one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "render/cpu/projection.hpp"
#include "render/cpu/simd_level.hpp"
#include "test_rasterizer_scenes.hpp"

namespace rmgs::render {
namespace {

struct Fixture {
  Camera cam = test::make_camera(97, 71);
  map::GaussiansT<double> gd;
  map::Gaussians gf;
  Fixture() {
    test::SceneParams sp;
    sp.n = 203;          // not a multiple of 8 or 16: the last vector is partial
    sp.xy_spread = 0.9;  // some off screen (culled) and some with clamped Jacobians
    sp.z_min = 0.5;
    gd = test::random_scene(cam, sp, 31);
    cam.near_m = 1.0;  // some in front of the near plane
    gf = gd.cast<float>();
  }
};

class EveryLevel : public ::testing::Test {
 protected:
  void TearDown() override { cpu::set_simd_level(before_); }
  cpu::SimdLevel before_ = cpu::simd_level();
};

TEST_F(EveryLevel, ProjectionMatchesDouble) {
  const Fixture f;
  cpu::ProjectedT<double> ref;
  cpu::project(f.gd, f.cam, ref);
  std::size_t culled = 0;
  for (int r : ref.radii)
    culled += r == 0;
  ASSERT_GT(culled, 5u);
  ASSERT_LT(culled, ref.size() - 50);
  for (const cpu::SimdLevel level : cpu::supported_simd_levels()) {
    SCOPED_TRACE(cpu::simd_level_name(level));
    cpu::set_simd_level(level);
    cpu::ProjectedT<float> p;
    cpu::project(f.gf, f.cam, p);
    EXPECT_EQ(p.radii, ref.radii);
    EXPECT_EQ(p.color_clamped, ref.color_clamped);
    EXPECT_LT(test::rel_err(p.means2d, ref.means2d), 1e-5);
    EXPECT_LT(test::rel_err(p.depths, ref.depths), 1e-5);
    EXPECT_LT(test::rel_err(p.conics, ref.conics), 1e-4);
    EXPECT_LT(test::rel_err(p.colors, ref.colors), 1e-5);
    EXPECT_LT(test::rel_err(p.opacities, ref.opacities), 1e-5);
    for (std::size_t i = 0; i < ref.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const double want = ref.extents[i][k];
        if (std::abs(want) >= 1e29) continue;  // "no bound": either representation
        EXPECT_NEAR(p.extents[i][k], want, 2e-5 * std::max(1.0, std::abs(want))) << i;
      }
  }
}

TEST_F(EveryLevel, ProjectionBackwardMatchesDoubleTermByTerm) {
  const Fixture f;
  cpu::ProjectedT<double> pd;
  cpu::project(f.gd, f.cam, pd);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> U(-1, 1);
  // Each kind of screen-space gradient alone: 0 means2d, 1 conics, 2 depths, 3 colours,
  // 4 opacities.
  for (int kind = 0; kind < 5; ++kind) {
    SCOPED_TRACE("screen gradient kind " + std::to_string(kind));
    cpu::ScreenGradsT<double> sgd;
    sgd.resize(f.gd.size());
    for (std::size_t i = 0; i < f.gd.size(); ++i) {
      if (kind == 0) sgd.means2d[i] = {U(rng), U(rng)};
      if (kind == 1) sgd.conics[i] = {U(rng), U(rng), U(rng)};
      if (kind == 2) sgd.depths[i] = U(rng);
      if (kind == 3) sgd.colors[i] = {U(rng), U(rng), U(rng)};
      if (kind == 4) sgd.opacities[i] = U(rng);
    }
    GaussianGradsT<double> ref;
    cpu::project_backward(f.gd, f.cam, pd, sgd, ref);
    cpu::ScreenGradsT<float> sgf;
    sgf.resize(f.gd.size());
    for (std::size_t i = 0; i < f.gd.size(); ++i) {
      sgf.means2d[i] = sgd.means2d[i].cast<float>();
      for (int k = 0; k < 3; ++k) {
        sgf.conics[i][k] = float(sgd.conics[i][k]);
        sgf.colors[i][k] = float(sgd.colors[i][k]);
      }
      sgf.depths[i] = float(sgd.depths[i]);
      sgf.opacities[i] = float(sgd.opacities[i]);
    }
    for (const cpu::SimdLevel level : cpu::supported_simd_levels()) {
      SCOPED_TRACE(cpu::simd_level_name(level));
      cpu::set_simd_level(level);
      cpu::ProjectedT<float> pf;
      cpu::project(f.gf, f.cam, pf);
      GaussianGrads out;
      out.params.resize(3);  // wrong shape: must be replaced
      cpu::project_backward(f.gf, f.cam, pf, sgf, out);
      ASSERT_EQ(out.params.size(), f.gd.size());
      EXPECT_LT(test::rel_err(out.params.means, ref.params.means), 2e-4);
      EXPECT_LT(test::rel_err(out.params.log_scales, ref.params.log_scales), 2e-4);
      EXPECT_LT(test::rel_err(out.params.rotations, ref.params.rotations), 2e-4);
      EXPECT_LT(test::rel_err(out.params.opacity_logits, ref.params.opacity_logits), 2e-4);
      EXPECT_LT(test::rel_err(out.params.sh, ref.params.sh), 2e-4);
      // Culled Gaussians get exact zeros, also when `out` held other values before.
      cpu::project_backward(f.gf, f.cam, pf, sgf, out);
      for (std::size_t i = 0; i < pd.size(); ++i)
        if (pd.radii[i] == 0) {
          EXPECT_EQ(out.params.means[i], Eigen::Vector3f::Zero()) << i;
          EXPECT_EQ(out.params.opacity_logits[i], 0.f) << i;
        }
    }
  }
}

}  // namespace
}  // namespace rmgs::render
