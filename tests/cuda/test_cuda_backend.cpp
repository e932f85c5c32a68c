// The CUDA Backend's state operations and training step against the CPU backend: add /
// snapshot / segment_ids round trips, remove, transform_segment, frozen segments, train
// steps from the same state (loss, counts, parameters), also with edits between them.
#include <gtest/gtest.h>

#include <random>

#include "cuda_test_util.hpp"

namespace rmgs::cuda::test {
namespace {

void expect_same_gaussians(const map::Gaussians& a, const map::Gaussians& b, double tol,
                           const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  ASSERT_EQ(a.sh_degree, b.sh_degree) << what;
  const auto close = [&](const float* x, const float* y, std::size_t n, const char* name) {
    for (std::size_t i = 0; i < n; ++i)
      ASSERT_NEAR(x[i], y[i], tol * (1.0 + std::abs(y[i])))
          << what << " " << name << "[" << i << "]";
  };
  close(a.means.data()->data(), b.means.data()->data(), 3 * a.size(), "means");
  close(a.log_scales.data()->data(), b.log_scales.data()->data(), 3 * a.size(), "log_scales");
  close(a.rotations.data()->data(), b.rotations.data()->data(), 4 * a.size(), "rotations");
  close(a.opacity_logits.data(), b.opacity_logits.data(), a.size(), "opacity");
  close(a.sh.data(), b.sh.data(), a.sh.size(), "sh");
}

TEST(CudaBackend, AddSnapshotRemoveTransformRoundTrips) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam = render::test::make_camera(48, 40);
  const map::Gaussians g1 = scene(cam, 37, 3, 21), g2 = scene(cam, 50, 3, 22);
  auto gpu = make("cuda"), cpu = make("cpu");
  for (auto* b : {gpu.get(), cpu.get()}) {
    b->add(g1, 7);
    b->add(map::Gaussians(3), 9);  // empty: no-op
    b->add(g2, 8);
  }
  EXPECT_EQ(gpu->size(), 87u);
  expect_same_gaussians(gpu->snapshot(), cpu->snapshot(), 0.0, "after add");
  EXPECT_EQ(gpu->segment_ids(), cpu->segment_ids());
  EXPECT_THROW(gpu->add(scene(cam, 3, 1, 5), 1), std::invalid_argument) << "SH degree differs";

  std::mt19937 rng(3);
  std::vector<std::uint8_t> rm(gpu->size());
  for (auto& r : rm)
    r = rng() % 3 == 0;
  gpu->remove(rm);
  cpu->remove(rm);
  EXPECT_EQ(gpu->size(), cpu->size());
  expect_same_gaussians(gpu->snapshot(), cpu->snapshot(), 0.0, "after remove");
  EXPECT_EQ(gpu->segment_ids(), cpu->segment_ids());
  EXPECT_THROW(gpu->remove(std::vector<std::uint8_t>(3, 0)), std::invalid_argument);

  const core::SE3 T(core::SO3::exp(core::Vec3(0.3, -0.1, 0.2)), core::Vec3(1.0, -2.0, 0.5));
  gpu->transform_segment(8, T);
  cpu->transform_segment(8, T);
  expect_same_gaussians(gpu->snapshot(), cpu->snapshot(), 1e-6, "after transform_segment");
  // Segment 7 untouched, bit for bit.
  const map::Gaussians s = gpu->snapshot();
  const std::vector<std::uint32_t> ids = gpu->segment_ids();
  const map::Gaussians c = cpu->snapshot();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (ids[i] == 7) {
      EXPECT_EQ(s.means[i], c.means[i]);
    }
  }
  EXPECT_EQ(gpu->render(cam).rgb.size(), std::size_t(3 * 48 * 40));

  std::vector<std::uint8_t> all(gpu->size(), 1);
  gpu->remove(all);
  EXPECT_EQ(gpu->size(), 0u);
  EXPECT_EQ(gpu->snapshot().size(), 0u);
}

// Targets: the scene rendered with perturbed colours and positions (a real residual).
render::TrainingView make_view(const render::Camera& cam, const map::Gaussians& g, unsigned seed) {
  map::Gaussians t = g;
  std::mt19937 rng(seed);
  std::normal_distribution<float> N(0.f, 1.f);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t.means[i] += 0.02f * Eigen::Vector3f(N(rng), N(rng), N(rng));
    t.sh_of(i)[0] += 0.2f * N(rng);
  }
  auto truth = make("cpu");
  truth->add(t, 0);
  const render::RenderImages img = truth->render(cam);
  render::TrainingView v;
  v.camera = cam;
  v.rgb = img.rgb;
  v.depth.resize(img.depth.size());
  for (std::size_t p = 0; p < img.depth.size(); ++p)
    v.depth[p] = img.normalized_depth(p);
  // A band of unsupervised columns. (Scattered single pixels would not do: the erosion of
  // the support mask, radius 2, would then leave no pixel supervised.)
  v.mask.assign(img.alpha.size(), 1);
  for (int y = 0; y < cam.height; ++y)
    for (int x = cam.width / 4; x < cam.width / 4 + 6; ++x)
      v.mask[std::size_t(y) * cam.width + x] = 0;
  return v;
}

// After `steps` Adam steps from the same state: each step moves a parameter by about ±lr
// wherever its gradient is not ~0, so the backends agree to rounding except where a tiny
// gradient's sign differs (a flip moves it by up to 2 lr in that step).
void expect_trained_alike(const map::Gaussians& a, const map::Gaussians& b,
                          const render::AdamConfig& A, int steps, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  std::size_t total = 0, off = 0;
  const auto check = [&](const float* x, const float* y, std::size_t n, float lr,
                         const char* name) {
    for (std::size_t i = 0; i < n; ++i) {
      const float d = std::abs(x[i] - y[i]);
      ASSERT_LE(d, (2.f * steps + 0.02f) * lr + 1e-5f * (1 + std::abs(y[i])))
          << what << " " << name << "[" << i << "]";
      off += d > 0.05f * lr + 1e-6f * (1 + std::abs(y[i]));
      ++total;
    }
  };
  check(a.means.data()->data(), b.means.data()->data(), 3 * a.size(), A.lr_means, "means");
  check(a.log_scales.data()->data(), b.log_scales.data()->data(), 3 * a.size(), A.lr_log_scales,
        "log_scales");
  check(a.rotations.data()->data(), b.rotations.data()->data(), 4 * a.size(), A.lr_rotations,
        "rotations");
  check(a.opacity_logits.data(), b.opacity_logits.data(), a.size(), A.lr_opacity, "opacity");
  check(a.sh.data(), b.sh.data(), a.sh.size(), A.lr_sh_dc, "sh");
  EXPECT_LT(double(off), 0.02 * double(total))
      << what << ": " << off << " of " << total << " values differ";
}

TEST(CudaBackend, TrainStepMatchesCpu) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam1 = render::test::make_camera(96, 72),
                       cam2 = render::test::make_camera(81, 53);
  const map::Gaussians g = scene(cam1, 300, 3, 31);
  render::BackendConfig cfg;
  cfg.training.support_alpha = 0.3;
  auto gpu = make("cuda", cfg), cpu = make("cpu", cfg);
  gpu->add(g, 0);
  cpu->add(g, 0);
  const render::TrainingView v1 = make_view(cam1, g, 1), v2 = make_view(cam2, g, 2);
  for (int step = 0; step < 2; ++step) {
    const render::TrainStepStats a = gpu->train_step({&v1, &v2});
    const render::TrainStepStats b = cpu->train_step({&v1, &v2});
    EXPECT_EQ(a.views, b.views);
    EXPECT_NEAR(a.loss, b.loss, 1e-4 * std::abs(b.loss) + 1e-6) << "step " << step;
    EXPECT_GT(b.masked_pixels, 0u);
    EXPECT_GT(b.loss, 0.0);
    EXPECT_NEAR(double(a.masked_pixels), double(b.masked_pixels), 2 + 0.002 * b.masked_pixels);
    EXPECT_NEAR(double(a.visible), double(b.visible), 1 + 0.01 * b.visible);
    EXPECT_NEAR(double(a.updated), double(b.updated), 1 + 0.01 * b.updated);
    EXPECT_GT(b.updated, 0u);
  }
  expect_trained_alike(gpu->snapshot(), cpu->snapshot(), cfg.training.adam, 2, "two steps");
}

// The optimizer state follows its Gaussians through remove, add and transform between
// steps, and frozen segments keep theirs: a wrong compaction of the Adam moments or step
// counts would show in the steps after the edit.
TEST(CudaBackend, EditsBetweenTrainStepsKeepTheOptimizerStateAsTheCpu) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam1 = render::test::make_camera(80, 60),
                       cam2 = render::test::make_camera(72, 54);
  const map::Gaussians g = scene(cam1, 250, 2, 51), extra = scene(cam1, 80, 2, 52);
  render::BackendConfig cfg;
  cfg.training.support_alpha = 0.3;
  auto gpu = make("cuda", cfg), cpu = make("cpu", cfg);
  const render::TrainingView v1 = make_view(cam1, g, 3), v2 = make_view(cam2, g, 4);
  // The first steps see a narrow strip only: Gaussians outside it keep step count 0, so a
  // count that does not follow its Gaussian changes the later steps' bias correction.
  const render::TrainingView strip = make_view(render::test::make_camera(24, 60, 80), g, 5);
  const auto both = [&](const auto& f) {
    f(*gpu);
    f(*cpu);
  };
  both([&](render::Backend& b) { b.add(g, 0); });
  int steps = 0;
  const auto step = [&](const std::string& what, bool narrow = false) {
    const std::vector<const render::TrainingView*> views =
        narrow ? std::vector<const render::TrainingView*>{&strip}
               : std::vector<const render::TrainingView*>{&v1, &v2};
    const render::TrainStepStats a = gpu->train_step(views);
    const render::TrainStepStats b = cpu->train_step(views);
    ++steps;
    EXPECT_NEAR(a.loss, b.loss, 1e-3 * std::abs(b.loss) + 1e-6) << what;
    EXPECT_NEAR(double(a.updated), double(b.updated), 1 + 0.01 * b.updated) << what;
    EXPECT_GT(b.updated, 0u) << what;
  };
  step("step 1", true);
  step("step 2", true);
  std::mt19937 rng(9);
  std::vector<std::uint8_t> rm(gpu->size());
  for (auto& r : rm)
    r = rng() % 4 == 0;
  both([&](render::Backend& b) {
    b.remove(rm);
    b.add(extra, 1);  // fresh Adam state
    b.transform_segment(
        1, core::SE3(core::SO3::exp(core::Vec3(0.02, -0.01, 0.03)), core::Vec3(0.01, 0.02, -0.01)));
    b.set_segment_frozen(0, true);
  });
  EXPECT_EQ(gpu->segment_ids(), cpu->segment_ids());
  const map::Gaussians before = gpu->snapshot();
  step("step 3, segment 0 frozen");
  const map::Gaussians after = gpu->snapshot();
  const std::vector<std::uint32_t> ids = gpu->segment_ids();
  for (std::size_t i = 0; i < after.size(); ++i)
    if (ids[i] == 0) {
      ASSERT_EQ(after.means[i], before.means[i]) << "frozen Gaussian " << i;
    }
  both([&](render::Backend& b) { b.set_segment_frozen(0, false); });
  step("step 4");
  step("step 5");
  expect_trained_alike(gpu->snapshot(), cpu->snapshot(), cfg.training.adam, steps,
                       "after edits and five steps");
}

TEST(CudaBackend, FrozenSegmentsRenderButDoNotMove) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam = render::test::make_camera(64, 48);
  const map::Gaussians g1 = scene(cam, 80, 1, 41), g2 = scene(cam, 80, 1, 42);
  auto gpu = make("cuda"), cpu = make("cpu");
  for (auto* b : {gpu.get(), cpu.get()}) {
    b->set_segment_frozen(2, true);  // before the add: new Gaussians of 2 start frozen
    b->add(g1, 1);
    b->add(g2, 2);
  }
  const render::TrainingView v = make_view(cam, g1, 5);
  const map::Gaussians before = gpu->snapshot();
  const render::TrainStepStats a = gpu->train_step({&v});
  const render::TrainStepStats b = cpu->train_step({&v});
  EXPECT_NEAR(double(a.updated), double(b.updated), 1 + 0.01 * b.updated);
  const map::Gaussians after = gpu->snapshot();
  const std::vector<std::uint32_t> ids = gpu->segment_ids();
  std::size_t moved = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    if (ids[i] == 2)
      EXPECT_EQ(after.means[i], before.means[i]) << i;
    else
      moved += after.means[i] != before.means[i];
  }
  EXPECT_GT(moved, 0u);
  gpu->set_segment_frozen(2, false);
  const map::Gaussians before2 = gpu->snapshot();
  gpu->train_step({&v});
  const map::Gaussians after2 = gpu->snapshot();
  std::size_t moved2 = 0;
  for (std::size_t i = 0; i < after2.size(); ++i)
    moved2 += ids[i] == 2 && after2.means[i] != before2.means[i];
  EXPECT_GT(moved2, 0u) << "unfrozen segment 2 must train";
}

TEST(CudaBackend, TrainStepChecksViewsAndHandlesEmptyMaps) {
  RMGS_REQUIRE_GPU();
  const render::Camera cam = render::test::make_camera(20, 10);
  auto gpu = make("cuda");
  render::TrainingView v;
  v.camera = cam;
  v.rgb.assign(3 * 20 * 10, 0.5f);
  const render::TrainStepStats s = gpu->train_step({&v});  // no Gaussians
  EXPECT_EQ(s.views, 0u);
  EXPECT_EQ(s.updated, 0u);
  render::TrainingView bad = v;
  bad.rgb.resize(7);
  EXPECT_THROW(gpu->train_step({&bad}), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::cuda::test
