#include <gtest/gtest.h>

#include <random>

#include "core/angle_between.hpp"
#include "render/backend.hpp"

namespace rmgs::render {
namespace {

Camera test_camera(int w = 48, int h = 40) {
  Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 40.0;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  return c;  // at the origin looking along +z
}

// A little wall of coloured blobs 3 m in front of the camera.
map::Gaussians blobs(int n, std::uint64_t seed, int degree = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  map::Gaussians g(degree);
  for (int i = 0; i < n; ++i) {
    std::vector<float> sh(g.sh_coeffs() * 3, 0.f);
    for (int c = 0; c < 3; ++c)
      sh[c] = 1.2f * u(rng);
    g.push_back({1.2f * u(rng), 1.0f * u(rng), 3.f + 0.3f * u(rng)},
                Eigen::Vector3f::Constant(std::log(0.25f)), {1, 0, 0, 0}, 1.5f, sh);
  }
  return g;
}

TEST(MakeBackend, KindsAndErrors) {
  BackendConfig c;
  c.kind = "cpu";
  EXPECT_EQ(make_backend(c)->name(), "cpu");
  c.kind = "auto";
  EXPECT_EQ(make_backend(c)->name(), "cpu") << "no CUDA backend in this build: auto is cpu";
  c.kind = "cuda";
  try {
    make_backend(c);
    FAIL() << "cuda must be refused";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cuda"), std::string::npos) << e.what();
  }
}

TEST(BackendConfig, ParsesAndRejectsUnknownKeys) {
  const auto root = core::ConfigNode::from_string(
      "render:\n  backend: cpu\n  loss: {lambda_ssim: 0.3, erode_radius_px: 4}\n"
      "  adam: {lr_means: 0.001}\n",
      "server.yaml");
  const BackendConfig c = parse_backend_config(root.child("render"));
  EXPECT_EQ(c.kind, "cpu");
  EXPECT_DOUBLE_EQ(c.training.weights.ssim, 0.3);
  EXPECT_EQ(c.training.erode_radius_px, 4);
  EXPECT_FLOAT_EQ(c.training.adam.lr_means, 0.001f);
  const auto bad = core::ConfigNode::from_string("render:\n  backend: gpu\n", "server.yaml");
  EXPECT_THROW(parse_backend_config(bad.child("render")), core::ConfigError);
  const auto typo = core::ConfigNode::from_string("render:\n  loss: {lamda_rgb: 1}\n", "s.yaml");
  try {
    parse_backend_config(typo.child("render"));
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("render.loss.lamda_rgb"), std::string::npos) << e.what();
  }
}

TEST(CpuBackend, SegmentsMoveFreezeAndRemove) {
  auto b = make_backend({});
  b->add(blobs(3, 1), 7);
  b->add(blobs(2, 2), 8);
  ASSERT_EQ(b->size(), 5u);
  EXPECT_THROW(b->add(blobs(1, 3, 0), 9), std::invalid_argument) << "SH degree is fixed";
  const core::SE3 T(core::SO3::exp({0, 0, 0.5}), {1, 2, 3});
  const map::Gaussians before = b->snapshot();
  b->transform_segment(8, T);
  const map::Gaussians after = b->snapshot();
  EXPECT_EQ(after.means[0], before.means[0]) << "segment 7 stays";
  const Eigen::Vector3f moved = (T * before.means[3].cast<double>()).cast<float>();
  EXPECT_LT((after.means[3] - moved).norm(), 1e-5f);
  // The whole rotation, q → q_T ⊗ q: w alone (cos 0.25 for identity blobs) passed a yaw of
  // −0.5 rad or one about another axis.
  EXPECT_LT(core::angle_between(core::so3_from_wxyz(after.rotations[3]),
                                T.rotation() * core::so3_from_wxyz(before.rotations[3])),
            1e-6);
  b->remove({0, 1, 0, 0, 1});
  EXPECT_EQ(b->size(), 3u);
  EXPECT_EQ(b->segment_ids(), (std::vector<std::uint32_t>{7, 7, 8}));
  EXPECT_THROW(b->remove({1}), std::invalid_argument);
}

TEST(CpuBackend, TrainingRecoversColoursAndLeavesFrozenSegmentsAlone) {
  const Camera cam = test_camera();
  BackendConfig cfg;
  cfg.training.erode_radius_px = 1;
  cfg.training.adam.lr_sh_dc = 0.05f;
  cfg.training.adam.lr_means = 1e-3f;
  // The target: the true map rendered.
  auto truth = make_backend(cfg);
  const map::Gaussians g = blobs(12, 5);
  truth->add(g, 0);
  TrainingView view;
  view.camera = cam;
  view.rgb = truth->render(cam).rgb;
  // The map to train: the same geometry, every colour wrong; one segment frozen.
  map::Gaussians wrong = g;
  for (float& v : wrong.sh)
    v *= -0.5f;
  map::Gaussians part_a = wrong, part_b = wrong;
  std::vector<std::uint8_t> first(12, 0), second(12, 1);
  for (int i = 0; i < 6; ++i)
    first[i] = 1, second[i] = 0;
  part_a.keep_if(first);
  part_b.keep_if(second);
  auto b = make_backend(cfg);
  b->add(part_a, 1);
  b->add(part_b, 2);
  b->set_segment_frozen(2, true);
  const map::Gaussians frozen_before = b->snapshot();
  double first_loss = 0, last_loss = 0;
  for (int it = 0; it < 120; ++it) {
    const TrainStepStats s = b->train_step({&view});
    if (it == 0) {
      first_loss = s.loss;
      EXPECT_GT(s.masked_pixels, 100u);
      EXPECT_GT(s.visible, s.updated) << "frozen Gaussians are visible but not updated";
    }
    last_loss = s.loss;
  }
  EXPECT_LT(last_loss, 0.6 * first_loss);
  const map::Gaussians after = b->snapshot();
  for (std::size_t i = 6; i < 12; ++i) {
    EXPECT_EQ(after.means[i], frozen_before.means[i]);
    EXPECT_EQ(after.sh_of(i)[0], frozen_before.sh_of(i)[0]);
  }
  EXPECT_NE(after.sh_of(0)[0], frozen_before.sh_of(0)[0]);
  TrainingView bad = view;
  bad.rgb.pop_back();
  EXPECT_THROW(b->train_step({&bad}), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::render

namespace rmgs::render {
namespace {

TEST(LookAt, TargetOnTheOpticalAxisAndZUpIsImageUp) {
  const Eigen::Vector3d eye(1, 2, 3), target(4, -2, 1);
  const core::SE3 T = look_at(eye, target);
  const Eigen::Vector3d p = T * target;
  EXPECT_NEAR(p.x(), 0, 1e-12);
  EXPECT_NEAR(p.y(), 0, 1e-12);
  EXPECT_NEAR(p.z(), (target - eye).norm(), 1e-12);
  EXPECT_LT((T * (target + Eigen::Vector3d::UnitZ())).y(), 0) << "world up is image up (-y)";
  const core::SE3 down = look_at({0, 0, 5}, {0, 0, 0});
  EXPECT_NEAR((down * Eigen::Vector3d(0, 0, 0)).z(), 5, 1e-12);
}

}  // namespace
}  // namespace rmgs::render
