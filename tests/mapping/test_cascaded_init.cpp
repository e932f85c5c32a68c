// Cascaded Gaussian initialization: each branch's formulas, the closest-point-per-pixel and
// closer-view rules, β, the ablation variants, config parsing, and the cascade fed by the
// generated ONNX model (make_test_ffm.py) through FfmRunner.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "core/error.hpp"
#include "ffm_test_model.hpp"
#include "mapping/cascaded_init.hpp"
#include "mapping/ffm/ffm_runner.hpp"

namespace rmgs::mapping {
namespace {

constexpr double kC0 = 0.28209479177387814;
constexpr int kW = 20, kH = 10;
constexpr double kF = 10.0;  // fx = fy

render::Camera camera(const core::SE3& T_camera_world) {
  render::Camera c;
  c.width = kW, c.height = kH, c.fx = kF, c.fy = kF, c.cx = 9.5, c.cy = 4.5;
  c.T_camera_world = T_camera_world;
  return c;
}

// The world point seen at pixel (u, v) at camera depth z.
Eigen::Vector3d at_pixel(const render::Camera& c, double u, double v, double z) {
  const Eigen::Vector3d p_c((u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z);
  return c.T_camera_world.inverse() * p_c;
}

// A rotated current camera, so camera → world rotation is not the identity.
core::SE3 rotated_pose() {
  return core::SE3(core::SO3::exp(Eigen::Vector3d(0.1, -0.3, 0.5)), Eigen::Vector3d(0.2, -1, 3));
}

map::WorldPoint point(const Eigen::Vector3d& p, std::uint8_t r = 0, std::uint8_t g = 0,
                      std::uint8_t b = 0, bool colored = true) {
  map::WorldPoint w;
  w.p = p;
  w.rgb = {r, g, b};
  w.colored = colored;
  return w;
}

// A hand-made voxel-PCA result: each point reliable or not with a distinct prior.
VoxelPcaResult priors(const std::vector<map::WorldPoint>& pts, const std::vector<int>& reliable) {
  VoxelPcaResult r;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    PointPrior p;
    p.p = pts[i].p;
    const Eigen::Quaterniond q(core::SO3::exp(Eigen::Vector3d(0.2 * i, 0.1, -0.3)).quaternion());
    p.rotation_wxyz = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    p.log_scale = Eigen::Vector3d(-3.0, -2.5, -2.0 + 0.01 * i);
    p.m = std::uint8_t(reliable[i]);
    r.points.push_back(p);
  }
  return r;
}

// Constant maps; valid only where u < valid_cols.
FfmPrediction prediction(int valid_cols, float opacity, const Eigen::Vector4f& q,
                         int sh_rest_count = 0) {
  FfmPrediction p;
  p.width = kW, p.height = kH, p.sh_rest_count = sh_rest_count;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      p.scale_ratio.insert(p.scale_ratio.end(), {1.0f, 2.0f, 4.0f});
      p.quat_wxyz.insert(p.quat_wxyz.end(), {q[0], q[1], q[2], q[3]});
      p.opacity.push_back(opacity);
      p.sh_dc.insert(p.sh_dc.end(), {0.1f, 0.2f, 0.3f});
      for (int k = 0; k < sh_rest_count; ++k)
        p.sh_rest.push_back(0.01f * float(k + 1));
      p.valid.push_back(u < valid_cols ? 1 : 0);
    }
  return p;
}

Eigen::Vector4f unit_quat() {
  return Eigen::Vector4f(1, 2, -1, 0.5).normalized();
}

CascadedInitConfig wide_beta() {
  CascadedInitConfig c;
  c.beta_min = 0.01, c.beta_max = 1.0;
  return c;
}

float logit(double p) {
  return float(std::log(p / (1 - p)));
}

void expect_quat(const Eigen::Vector4f& got, const Eigen::Quaterniond& want) {
  // q and -q are one rotation.
  const Eigen::Vector4f w(float(want.w()), float(want.x()), float(want.y()), float(want.z()));
  const float sign = got.dot(w) < 0 ? -1.0f : 1.0f;
  EXPECT_LT((got * sign - w).norm(), 1e-5f) << got.transpose() << " vs " << w.transpose();
}

void expect_vec(const Eigen::Vector3f& got, const Eigen::Vector3d& want, float tol = 1e-5f) {
  EXPECT_LT((got.cast<double>() - want).norm(), tol)
      << got.transpose() << " vs " << want.transpose();
}

TEST(CascadedInit, WithoutPredictionsReliablePointsTakePcaOthersTheHeuristic) {
  const render::Camera cur = camera(rotated_pose());
  const render::Camera prev = camera(core::SE3(core::SO3(), Eigen::Vector3d(0, 0, 50)));
  const std::vector<map::WorldPoint> pts = {
      point(at_pixel(cur, 3, 4, 2.0), 255, 0, 128), point(at_pixel(cur, 12, 6, 4.0), 10, 200, 30),
      point(at_pixel(cur, 5, 2, 6.0), 0, 0, 0, false), point(at_pixel(cur, 7, 7, 8.0), 90, 90, 90)};
  const VoxelPcaResult pca = priors(pts, {1, 0, 0, 0});
  const CascadedInitResult r =
      cascaded_init(pts, pca, InitView{cur, nullptr}, InitView{prev, nullptr}, wide_beta());
  ASSERT_EQ(r.gaussians.size(), 4u);
  r.gaussians.check_consistent();
  EXPECT_EQ(r.pca_count, 1u);
  EXPECT_EQ(r.heuristic_count, 3u);
  EXPECT_EQ(r.model_count, 0u);
  EXPECT_DOUBLE_EQ(r.beta, 0.25);  // 1 reliable without model of 4 points
  EXPECT_EQ(r.sources[0], InitSource::kPca);
  expect_quat(r.gaussians.rotations[0],
              Eigen::Quaterniond(pca.points[0].rotation_wxyz[0], pca.points[0].rotation_wxyz[1],
                                 pca.points[0].rotation_wxyz[2], pca.points[0].rotation_wxyz[3]));
  expect_vec(r.gaussians.log_scales[0], pca.points[0].log_scale.array() + std::log(0.25));
  const double depths[] = {2, 4, 6, 8};
  for (int i = 1; i < 4; ++i) {
    EXPECT_EQ(r.sources[i], InitSource::kHeuristic);
    expect_quat(r.gaussians.rotations[i], Eigen::Quaterniond::Identity());
    expect_vec(r.gaussians.log_scales[i], Eigen::Vector3d::Constant(std::log(depths[i] / kF)));
  }
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_FLOAT_EQ(r.gaussians.opacity_logits[i], 0.0f);  // opacity 0.5
    expect_vec(r.gaussians.means[i], pts[i].p);
    // Rendered colour C0·DC + 0.5 gives the point colour back; uncoloured: grey.
    for (int c = 0; c < 3; ++c) {
      const double colour = kC0 * r.gaussians.sh_of(i)[c] + 0.5;
      EXPECT_NEAR(colour, pts[i].colored ? pts[i].rgb[c] / 255.0 : 0.5, 1e-6);
    }
  }
}

TEST(CascadedInit, BetaIsClampedToItsBounds) {
  const render::Camera cur = camera(core::SE3());
  const std::vector<map::WorldPoint> pts = {point(at_pixel(cur, 3, 4, 2.0)),
                                            point(at_pixel(cur, 4, 4, 2.0))};
  CascadedInitConfig c;  // defaults [0.5, 1]
  const InitView v{cur, nullptr};
  EXPECT_DOUBLE_EQ(cascaded_init(pts, priors(pts, {1, 0}), v, v, c).beta, 0.5);
  c.beta_min = 0.6;
  EXPECT_DOUBLE_EQ(cascaded_init(pts, priors(pts, {1, 0}), v, v, c).beta, 0.6);
  c.beta_max = 0.8;
  const CascadedInitResult all = cascaded_init(pts, priors(pts, {1, 1}), v, v, c);
  EXPECT_DOUBLE_EQ(all.beta, 0.8);
  expect_vec(all.gaussians.log_scales[1],
             priors(pts, {1, 1}).points[1].log_scale.array() + std::log(0.8));
}

TEST(CascadedInit, ModelValuesWhereValidFallbackElsewhere) {
  const render::Camera cur = camera(rotated_pose());
  const render::Camera prev = camera(core::SE3(core::SO3(), Eigen::Vector3d(0, 0, 50)));
  const FfmPrediction pred = prediction(kW / 2, 0.8f, unit_quat(), 9);
  // Left half (sampled pixels all valid) and right half, reliable and not.
  const std::vector<map::WorldPoint> pts = {
      point(at_pixel(cur, 2.5, 3.25, 3.0), 200, 100, 50),
      point(at_pixel(cur, 8.0, 5.0, 5.0), 0, 0, 0, false), point(at_pixel(cur, 14.0, 3.0, 4.0)),
      point(at_pixel(cur, 16.5, 7.0, 6.0)),
      point(at_pixel(cur, 9.5, 2.0, 2.0))};  // straddles the last valid column: invalid
  const VoxelPcaResult pca = priors(pts, {1, 0, 1, 0, 0});
  CascadedInitConfig cfg = wide_beta();
  cfg.sh_degree = 1;
  const CascadedInitResult r =
      cascaded_init(pts, pca, InitView{cur, &pred}, InitView{prev, nullptr}, cfg);
  ASSERT_EQ(r.sources.size(), 5u);
  EXPECT_EQ(r.sources[0], InitSource::kModel);
  EXPECT_EQ(r.sources[1], InitSource::kModel);
  EXPECT_EQ(r.sources[2], InitSource::kPca);
  EXPECT_EQ(r.sources[3], InitSource::kHeuristic);
  EXPECT_EQ(r.sources[4], InitSource::kHeuristic);
  EXPECT_EQ(r.model_count, 2u);
  EXPECT_DOUBLE_EQ(r.beta, 0.2);  // point 2 only; point 0 is reliable but has the model
  const Eigen::Quaterniond q_c(unit_quat()[0], unit_quat()[1], unit_quat()[2], unit_quat()[3]);
  const Eigen::Quaterniond q_w = cur.T_camera_world.rotation().quaternion().inverse() * q_c;
  // a = (1, 2, 4) / cbrt(8) = (0.5, 1, 2).
  const Eigen::Vector3d log_a(std::log(0.5), 0.0, std::log(2.0));
  const double depth[] = {3.0, 5.0};
  for (int i = 0; i < 2; ++i) {
    expect_quat(r.gaussians.rotations[i], q_w);
    expect_vec(r.gaussians.log_scales[i], log_a.array() + std::log(depth[i] / kF));
    EXPECT_NEAR(r.gaussians.opacity_logits[i], logit(0.8), 1e-5);
    const float* sh = r.gaussians.sh_of(i);
    // Higher SH: PLY channel-major f_rest[c * 3 + k] → coefficient k + 1, channel c.
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(sh[(k + 1) * 3 + c], 0.01f * float(c * 3 + k + 1), 1e-7) << i << k << c;
  }
  // DC: the coloured point keeps its colour (paper), the uncoloured one takes the model's.
  EXPECT_NEAR(kC0 * r.gaussians.sh_of(0)[0] + 0.5, 200 / 255.0, 1e-6);
  EXPECT_NEAR(r.gaussians.sh_of(1)[2], 0.3f, 1e-7);
  expect_vec(r.gaussians.log_scales[2], pca.points[2].log_scale.array() + std::log(0.2));
  expect_vec(r.gaussians.log_scales[3], Eigen::Vector3d::Constant(std::log(6.0 / kF)));
  for (int i = 2; i < 5; ++i) {
    EXPECT_FLOAT_EQ(r.gaussians.opacity_logits[i], 0.0f);
    for (int k = 3; k < 12; ++k)
      EXPECT_EQ(r.gaussians.sh_of(i)[k], 0.0f);  // higher SH zero off the model branch
  }
  // model_sh_dc: the model's DC for every model point.
  cfg.model_sh_dc = true;
  const CascadedInitResult m =
      cascaded_init(pts, pca, InitView{cur, &pred}, InitView{prev, nullptr}, cfg);
  EXPECT_NEAR(m.gaussians.sh_of(0)[0], 0.1f, 1e-7);
  EXPECT_NEAR(m.gaussians.sh_of(2)[0], float((0 - 0.5) / kC0), 1e-5);  // pca keeps colour
}

TEST(CascadedInit, OnlyTheClosestPointAtAPixelTakesTheModel) {
  const render::Camera cur = camera(rotated_pose());
  const render::Camera prev = camera(core::SE3(core::SO3(), Eigen::Vector3d(0, 0, 50)));
  const FfmPrediction pred = prediction(kW / 2, 0.8f, unit_quat());
  // Both round to pixel (4, 4); the far one is listed first so order does not decide.
  const std::vector<map::WorldPoint> pts = {point(at_pixel(cur, 4.2, 3.9, 7.0)),
                                            point(at_pixel(cur, 3.8, 4.1, 3.0)),
                                            point(at_pixel(cur, 6.0, 4.0, 9.0))};
  const VoxelPcaResult pca = priors(pts, {0, 0, 0});
  const CascadedInitResult r =
      cascaded_init(pts, pca, InitView{cur, &pred}, InitView{prev, nullptr}, wide_beta());
  EXPECT_EQ(r.sources[0], InitSource::kHeuristic);
  EXPECT_EQ(r.sources[1], InitSource::kModel);
  EXPECT_EQ(r.sources[2], InitSource::kModel);  // alone at its pixel
  expect_vec(r.gaussians.log_scales[0], Eigen::Vector3d::Constant(std::log(7.0 / kF)));
}

TEST(CascadedInit, TheCloserValidViewWins) {
  const render::Camera cur = camera(core::SE3());
  // The previous camera 2 m behind the current one, same orientation.
  const render::Camera prev = camera(core::SE3(core::SO3(), Eigen::Vector3d(0, 0, 2)));
  const FfmPrediction near_pred = prediction(kW / 2, 0.8f, unit_quat());
  const FfmPrediction far_pred = prediction(kW, 0.3f, Eigen::Vector4f(1, 0, 0, 0));
  const std::vector<map::WorldPoint> pts = {
      point(at_pixel(cur, 3.0, 4.0, 4.0)),   // valid in both: the current (closer) view
      point(at_pixel(cur, 15.0, 4.0, 4.0)),  // invalid in the current view: the previous
      point(at_pixel(prev, 3.0, 5.0, 1.0))   // behind the current camera: previous only
  };
  const VoxelPcaResult pca = priors(pts, {0, 0, 0});
  const CascadedInitResult r =
      cascaded_init(pts, pca, InitView{cur, &near_pred}, InitView{prev, &far_pred}, wide_beta());
  ASSERT_EQ(r.model_count, 3u);
  EXPECT_NEAR(r.gaussians.opacity_logits[0], logit(0.8), 1e-5);
  expect_vec(r.gaussians.log_scales[0],
             Eigen::Vector3d(std::log(0.5), 0, std::log(2.0)).array() + std::log(4.0 / kF));
  for (int i = 1; i < 3; ++i) {
    EXPECT_NEAR(r.gaussians.opacity_logits[i], logit(0.3), 1e-5);
    expect_quat(r.gaussians.rotations[i], Eigen::Quaterniond::Identity());
  }
  // Depth in the previous view: 4 + 2 m for point 1, 1 m for point 2.
  const Eigen::Vector3d log_a(std::log(0.5), 0.0, std::log(2.0));
  expect_vec(r.gaussians.log_scales[1], log_a.array() + std::log(6.0 / kF));
  expect_vec(r.gaussians.log_scales[2], log_a.array() + std::log(1.0 / kF));
  // Occluded at its pixel in the closer view: the farther view's prediction.
  const std::vector<map::WorldPoint> occl = {point(at_pixel(cur, 3.0, 4.0, 1.0)),
                                             point(at_pixel(cur, 3.0, 4.0, 4.0))};
  const render::Camera side =
      camera(core::SE3(core::SO3::exp(Eigen::Vector3d(0, 0.3, 0)), Eigen::Vector3d(0, 0, 1)));
  const CascadedInitResult o = cascaded_init(occl, priors(occl, {0, 0}), InitView{cur, &near_pred},
                                             InitView{side, &far_pred}, wide_beta());
  ASSERT_EQ(o.sources[1], InitSource::kModel);
  EXPECT_NEAR(o.gaussians.opacity_logits[0], logit(0.8), 1e-5);
  EXPECT_NEAR(o.gaussians.opacity_logits[1], logit(0.3), 1e-5);
}

TEST(CascadedInit, HeuristicForAPointInNoViewUsesTheNearerCameraCentre) {
  const render::Camera cur = camera(core::SE3());
  const render::Camera prev = camera(core::SE3(core::SO3(), Eigen::Vector3d(0, 0, -10)));
  // Behind both cameras: 3 m from the current centre, 13 m from the previous one.
  const std::vector<map::WorldPoint> pts = {point(Eigen::Vector3d(0, 0, -3))};
  const CascadedInitResult r = cascaded_init(pts, priors(pts, {0}), InitView{cur, nullptr},
                                             InitView{prev, nullptr}, wide_beta());
  expect_vec(r.gaussians.log_scales[0], Eigen::Vector3d::Constant(std::log(3.0 / kF)));
}

TEST(CascadedInit, ScalesAreClamped) {
  const render::Camera cur = camera(core::SE3());
  const std::vector<map::WorldPoint> pts = {point(at_pixel(cur, 3, 3, 0.05)),
                                            point(at_pixel(cur, 3, 5, 500.0))};
  CascadedInitConfig c = wide_beta();
  c.min_scale_m = 0.01, c.max_scale_m = 1.0;
  const CascadedInitResult r =
      cascaded_init(pts, priors(pts, {0, 0}), InitView{cur, nullptr}, InitView{cur, nullptr}, c);
  expect_vec(r.gaussians.log_scales[0], Eigen::Vector3d::Constant(std::log(0.01)));
  expect_vec(r.gaussians.log_scales[1], Eigen::Vector3d::Constant(0.0));
}

TEST(CascadedInit, VariantsSelectBranchesAndCountsAddUp) {
  const render::Camera cur = camera(rotated_pose());
  const FfmPrediction pred = prediction(kW / 2, 0.8f, unit_quat());
  // Model-valid reliable, model-valid unreliable, invalid reliable, invalid unreliable.
  const std::vector<map::WorldPoint> pts = {
      point(at_pixel(cur, 2, 2, 3)), point(at_pixel(cur, 4, 6, 3)), point(at_pixel(cur, 14, 2, 3)),
      point(at_pixel(cur, 16, 6, 3))};
  const VoxelPcaResult pca = priors(pts, {1, 0, 1, 0});
  const InitView v{cur, &pred}, none{cur, nullptr};
  using S = InitSource;
  const struct {
    InitVariant variant;
    std::vector<S> want;
  } cases[] = {
      {InitVariant::kFull, {S::kModel, S::kModel, S::kPca, S::kHeuristic}},
      {InitVariant::kNoFfm, {S::kPca, S::kHeuristic, S::kPca, S::kHeuristic}},
      {InitVariant::kNoPca, {S::kModel, S::kModel, S::kHeuristic, S::kHeuristic}},
      {InitVariant::kPoints, {S::kHeuristic, S::kHeuristic, S::kHeuristic, S::kHeuristic}}};
  for (const auto& c : cases) {
    SCOPED_TRACE(to_string(c.variant));
    EXPECT_EQ(parse_init_variant(to_string(c.variant)), c.variant);
    const CascadedInitResult r = cascaded_init(pts, pca, v, none, wide_beta(), c.variant);
    EXPECT_EQ(r.sources, c.want);
    EXPECT_EQ(r.model_count + r.pca_count + r.heuristic_count, pts.size());
    std::size_t model = 0;
    for (S s : r.sources)
      model += s == S::kModel;
    EXPECT_EQ(r.model_count, model);
  }
  EXPECT_THROW(parse_init_variant("nopca"), std::invalid_argument);
  // Without a model, full = no_ffm (the paper's "w/o FFM").
  EXPECT_EQ(cascaded_init(pts, pca, none, none, wide_beta()).sources,
            (std::vector<S>{S::kPca, S::kHeuristic, S::kPca, S::kHeuristic}));
}

TEST(CascadedInit, EmptyInputAndMismatchedSizes) {
  const render::Camera cur = camera(core::SE3());
  const CascadedInitResult r =
      cascaded_init({}, VoxelPcaResult{}, InitView{cur, nullptr}, InitView{cur, nullptr}, {});
  EXPECT_EQ(r.gaussians.size(), 0u);
  EXPECT_EQ(r.model_count + r.pca_count + r.heuristic_count, 0u);
  const std::vector<map::WorldPoint> pts = {point(Eigen::Vector3d(0, 0, 1))};
  EXPECT_THROW(
      cascaded_init(pts, VoxelPcaResult{}, InitView{cur, nullptr}, InitView{cur, nullptr}, {}),
      std::invalid_argument);
  FfmPrediction small = prediction(kW, 0.5f, unit_quat());
  small.width = kW - 1;
  EXPECT_THROW(
      cascaded_init(pts, priors(pts, {0}), InitView{cur, &small}, InitView{cur, nullptr}, {}),
      std::invalid_argument);
}

TEST(CascadedInitConfig, DefaultsAndErrors) {
  const auto parse = [](const std::string& yaml) {
    return parse_cascaded_init_config(core::ConfigNode::from_string(yaml, "<test>"));
  };
  const CascadedInitConfig d = parse("{}");
  EXPECT_DOUBLE_EQ(d.initial_opacity, 0.5);
  EXPECT_DOUBLE_EQ(d.beta_min, 0.5);
  EXPECT_DOUBLE_EQ(d.beta_max, 1.0);
  EXPECT_EQ(d.sh_degree, 0);
  EXPECT_FALSE(d.model_sh_dc);
  const CascadedInitConfig c = parse(
      "{initial_opacity: 0.1, beta_min: 0.2, beta_max: 0.3, sh_degree: 3, min_scale_m: 0.002,"
      " max_scale_m: 5, model_sh_dc: true}");
  EXPECT_DOUBLE_EQ(c.initial_opacity, 0.1);
  EXPECT_DOUBLE_EQ(c.beta_max, 0.3);
  EXPECT_EQ(c.sh_degree, 3);
  EXPECT_DOUBLE_EQ(c.max_scale_m, 5.0);
  EXPECT_TRUE(c.model_sh_dc);
  const auto message = [&](const std::string& yaml) {
    try {
      parse(yaml);
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{beta_mn: 1}").find("beta_mn"), std::string::npos);
  EXPECT_NE(message("{beta_min: 2, beta_max: 1}").find("beta_min"), std::string::npos);
  EXPECT_NE(message("{sh_degree: 4}").find("sh_degree"), std::string::npos);
  EXPECT_NE(message("{initial_opacity: 1}").find("initial_opacity"), std::string::npos);
}

// ---- The generated ONNX model (tests/mapping/make_test_ffm.py) through FfmRunner.


TEST(CascadedInit, GeneratedModelValuesWhereValidFallbackElsewhere) {
  REQUIRE_TEST_MODEL();
  const FfmConfig fc = parse_ffm_config(core::ConfigNode::from_string(
      "model: " + test::test_model() +
          "\ninput: {current: current, previous: previous, width: 8, height: 8}\n"
          "outputs:\n  scale_ratio: {tensor: scale}\n  quaternion: {tensor: quat}\n"
          "  opacity: {tensor: opacity}\n  sh_dc: {tensor: sh}\n"
          "  sh_rest: {tensor: extra, first_channel: 1, degree: 1}\n"
          "  validity: {tensor: valid, threshold: 0.5}\n",
      "<test>"));
  const auto runner = make_ffm_runner(fc);
  ASSERT_NE(runner, nullptr);
  // Current image red for u < 4 (the model's validity), previous all red (opacity σ(1)).
  std::vector<std::uint8_t> cur(8 * 8 * 3, 0), prev(8 * 8 * 3, 0);
  for (int i = 0; i < 64; ++i) {
    cur[3 * i] = (i % 8) < 4 ? 255 : 0;
    prev[3 * i] = 255;
  }
  const FfmPrediction pred =
      runner->predict(Rgb8View(cur.data(), 8, 8, 3), Rgb8View(prev.data(), 8, 8, 3));
  render::Camera cam;
  cam.width = 8, cam.height = 8, cam.fx = 8, cam.fy = 8, cam.cx = 3.5, cam.cy = 3.5;
  cam.T_camera_world = rotated_pose();
  ASSERT_EQ(pred.width, 8);
  const std::vector<map::WorldPoint> pts = {point(at_pixel(cam, 1.0, 2.0, 2.0), 0, 255, 0),
                                            point(at_pixel(cam, 2.5, 5.5, 3.0), 0, 0, 0, false),
                                            point(at_pixel(cam, 5.0, 2.0, 2.0)),
                                            point(at_pixel(cam, 6.0, 6.0, 4.0))};
  const VoxelPcaResult pca = priors(pts, {0, 1, 1, 0});
  CascadedInitConfig cfg = wide_beta();
  cfg.sh_degree = 1;
  const CascadedInitResult r =
      cascaded_init(pts, pca, InitView{cam, &pred}, InitView{cam, nullptr}, cfg);
  EXPECT_EQ(r.sources, (std::vector<InitSource>{InitSource::kModel, InitSource::kModel,
                                                InitSource::kPca, InitSource::kHeuristic}));
  // The model's constant quaternion (2, 0, 2, 0) normalized, rotated to the world.
  const Eigen::Quaterniond q_c(std::sqrt(0.5), 0, std::sqrt(0.5), 0);
  const Eigen::Quaterniond q_w = cam.T_camera_world.rotation().quaternion().inverse() * q_c;
  const Eigen::Vector3d log_a(std::log(0.5), 0.0, std::log(2.0));  // (1, 2, 4) / 2
  const double depth[] = {2.0, 3.0};
  for (int i = 0; i < 2; ++i) {
    expect_quat(r.gaussians.rotations[i], q_w);
    expect_vec(r.gaussians.log_scales[i], log_a.array() + std::log(depth[i] / 8.0), 1e-4f);
    EXPECT_NEAR(r.gaussians.opacity_logits[i], 1.0f, 1e-4f);  // logit(σ(1))
    // "extra" channels 1..9 = 0.1..0.9 in f_rest order: coefficient 1 is (0.1, 0.4, 0.7).
    const float* sh = r.gaussians.sh_of(i);
    EXPECT_NEAR(sh[3], 0.1f, 1e-5f);
    EXPECT_NEAR(sh[4], 0.4f, 1e-5f);
    EXPECT_NEAR(sh[5], 0.7f, 1e-5f);
  }
  // DC: point 0 keeps its colour; uncoloured point 1 takes the model's "current − 0.5".
  EXPECT_NEAR(kC0 * r.gaussians.sh_of(0)[1] + 0.5, 1.0, 1e-6);
  EXPECT_NEAR(r.gaussians.sh_of(1)[0], 0.5f, 1e-5f);
  EXPECT_NEAR(r.gaussians.sh_of(1)[1], -0.5f, 1e-5f);
  expect_vec(r.gaussians.log_scales[2], pca.points[2].log_scale.array() + std::log(0.25));
  expect_vec(r.gaussians.log_scales[3], Eigen::Vector3d::Constant(std::log(4.0 / 8.0)));
  EXPECT_FLOAT_EQ(r.gaussians.opacity_logits[3], 0.0f);
}

}  // namespace
}  // namespace rmgs::mapping
