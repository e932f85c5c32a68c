// The photometric update on rendered textured scenes: it keeps a true prior, corrects a
// perturbed one, fixes the corridor axis that geometry leaves free, estimates the exposure,
// rejects an occluded region, and survives degenerate input.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "frontend/visual/visual_update.hpp"
#include "visual_test_scene.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using namespace rmgs::frontend::visual_test;

namespace {

constexpr double kDeg = M_PI / 180.0;

const NavState kRef = state_at(Vec3::Zero(), Vec3::Zero());
const NavState kCur = state_at(Vec3(0.10, -0.04, 0.02), Vec3(0.005, -0.01, 0.015));

struct RefFrame {
  RenderOut img;
  std::vector<Vec3> lidar;
};
RefFrame reference_frame(const Scene& scene, const NavState& x_ref) {
  return {render(scene, rig_intrinsics(), camera_pose(x_ref)),
          surface_points(scene, rig_intrinsics(), camera_pose(x_ref), 4)};
}
// The room seen from kRef, and its current frame at kCur, rendered once.
const RefFrame& room_reference() {
  static const RefFrame r = reference_frame(room_scene(), kRef);
  return r;
}
const RenderOut& room_current() {
  static const RenderOut r = render(room_scene(), rig_intrinsics(), camera_pose(kCur));
  return r;
}

// A VisualUpdate whose map holds the points of one reference frame at x_ref.
VisualUpdate mapped(const RefFrame& ref, const NavState& x_ref, VisualConfig cfg = {}) {
  VisualUpdate v(cfg, rig_intrinsics(), rig_T_imu_camera());
  v.add_frame(ref.img.image, x_ref, ref.lidar);
  return v;
}
VisualUpdate mapped_room(VisualConfig cfg = {}) {
  return mapped(room_reference(), kRef, cfg);
}

}  // namespace

TEST(VisualUpdate, TruePriorStaysPut) {
  VisualUpdate v = mapped_room();
  ASSERT_GT(v.map().size(), 80u);
  Belief b{kCur, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
  const VisualUpdateStats st = v.update(room_current().image, b);
  ASSERT_TRUE(st.applied) << int(st.outcome);
  // Measured 0.1 mm / 0.0007°, bounded at about 4×.
  EXPECT_LT(pos_err(b.x, kCur), 4e-4);
  EXPECT_LT(rot_err(b.x, kCur), 0.003 * kDeg);
  EXPECT_NEAR(b.x.inv_exposure, 1.0, 0.01);
  EXPECT_GT(st.used, 80);
  EXPECT_EQ(st.levels, 4);
  EXPECT_LT(st.final_rms_error, 6.0);
  // The posterior is tighter than the prior on every pose axis.
  for (int i = 0; i < 6; ++i)
    EXPECT_LT(b.P(i, i), prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)(i, i));
}

TEST(VisualUpdate, PerturbedPriorIsCorrected) {
  VisualUpdate v = mapped_room();
  NavState prior = kCur;
  prior.p_world_imu += Vec3(0.03, -0.03, 0.025);  // 4.9 cm
  prior.R_world_imu = prior.R_world_imu.boxplus(Vec3(0.3, -0.25, 0.3).normalized() * 0.5 * kDeg);
  Belief b{prior, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
  const double e_pos0 = pos_err(prior, kCur), e_rot0 = rot_err(prior, kCur);
  const VisualUpdateStats st = v.update(room_current().image, b);
  ASSERT_TRUE(st.applied) << int(st.outcome);
  EXPECT_LT(pos_err(b.x, kCur), e_pos0 / 5) << pos_err(b.x, kCur);
  EXPECT_LT(rot_err(b.x, kCur), e_rot0 / 5) << rot_err(b.x, kCur) / kDeg;
  EXPECT_GT(st.iterations, 3);
  EXPECT_EQ(st.outliers, 0);
}

// A camera that disagrees with a confident prior (the LiDAR's posterior in livo): a 4.9 cm
// offset against 5 mm of prior σ is ~10σ. Unlimited, the camera moves the pose all the way;
// with max_correction_nis it moves it exactly that many squared σ, toward the image.
TEST(VisualUpdate, MaxCorrectionNisLimitsHowFarTheCameraPullsAConfidentPrior) {
  NavState prior = kCur;
  prior.p_world_imu += Vec3(0.03, -0.03, 0.025);
  const StateCov P0 = prior_cov(0.05 * kDeg, Vec3::Constant(0.005), 0.05);
  const auto run = [&](double max_nis, VisualUpdateStats* st) {
    VisualConfig cfg;
    cfg.max_correction_nis = max_nis;
    VisualUpdate v = mapped_room(cfg);
    Belief b{prior, P0};
    *st = v.update(room_current().image, b);
    return b;
  };
  VisualUpdateStats free_st, capped_st;
  const Belief free_b = run(0, &free_st), capped_b = run(9, &capped_st);
  ASSERT_TRUE(free_st.applied && capped_st.applied);
  EXPECT_GT(free_st.correction_nis, 50);  // it disagrees by far more than the cap
  EXPECT_EQ(free_st.information_scale, 1);
  EXPECT_NEAR(capped_st.correction_nis, 9, 0.1);
  EXPECT_LT(capped_st.information_scale, 0.5);
  EXPECT_GT(capped_st.information_scale, 0);
  // Toward the image, not as far: the error shrinks, but less than without the cap.
  const double e0 = pos_err(prior, kCur);
  std::printf("[ visual  ] nis %.1f -> %.2f (scale %.3f), error %.1f -> %.1f (free) / %.1f mm\n",
              free_st.correction_nis, capped_st.correction_nis, capped_st.information_scale,
              1e3 * e0, 1e3 * pos_err(free_b.x, kCur), 1e3 * pos_err(capped_b.x, kCur));
  EXPECT_LT(pos_err(free_b.x, kCur), 0.25 * e0);
  EXPECT_LT(pos_err(capped_b.x, kCur), 0.9 * e0);
  EXPECT_GT(pos_err(capped_b.x, kCur), 3 * pos_err(free_b.x, kCur));
  // The limited camera also claims less: its posterior is wider.
  EXPECT_GT(capped_b.P(kPos, kPos), free_b.P(kPos, kPos));
}

// While the calibration settles (the estimator's calibration.settle_s) the update is told
// not to estimate it: the calibration block keeps its estimate and its covariance exactly.
TEST(VisualUpdate, HeldCalibrationIsNeitherMovedNorNarrowed) {
  NavState prior = kCur;
  prior.p_world_imu += Vec3(0.01, -0.01, 0.01);
  const auto run = [&](bool estimate) {
    VisualConfig cfg;
    cfg.calibration.estimate_rotation = true;
    VisualUpdate v = mapped_room(cfg);
    Belief b{prior, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
    set_calibration_prior(cfg.calibration, &b);
    const StateCov P0 = b.P;
    EXPECT_TRUE(v.update(room_current().image, b, cv::Mat(), Vec3::Zero(), 0, estimate).applied);
    return std::make_pair(b, P0);
  };
  const auto [held, held_P0] = run(false);
  EXPECT_EQ(held.x.camera_time_correction_s, 0.0);
  EXPECT_EQ((held.P.block<kCamDim, kCamDim>(kCamRot, kCamRot) -
             held_P0.block<kCamDim, kCamDim>(kCamRot, kCamRot))
                .cwiseAbs()
                .maxCoeff(),
            0.0);
  EXPECT_LT(pos_err(held.x, kCur), 0.005);  // the pose is still corrected
  const auto [est, est_P0] = run(true);
  EXPECT_LT(est.P(kCamRot, kCamRot), est_P0(kCamRot, kCamRot));  // estimated: it learns
}

TEST(VisualUpdate, FixesTheCorridorAxisThatGeometryLeavesFree) {
  const Scene corridor = corridor_scene();
  const NavState ref = state_at(Vec3::Zero(), Vec3::Zero());
  const NavState cur = state_at(Vec3(0.3, 0.02, -0.01), Vec3(0, 0, 0.01));
  VisualUpdate v = mapped(reference_frame(corridor, ref), ref);
  NavState prior = cur;
  prior.p_world_imu.x() += 0.10;  // what a degenerate LiDAR update leaves
  // Tight across the corridor, loose along it.
  Belief b{prior, prior_cov(0.2 * kDeg, Vec3(0.3, 0.01, 0.01), 0.05)};
  const RenderOut img = render(corridor, rig_intrinsics(), camera_pose(cur));
  const VisualUpdateStats st = v.update(img.image, b);
  ASSERT_TRUE(st.applied) << int(st.outcome);
  EXPECT_LT(std::abs(b.x.p_world_imu.x() - cur.p_world_imu.x()), 0.01)
      << b.x.p_world_imu.transpose();
  EXPECT_LT(pos_err(b.x, cur), 0.01);
  EXPECT_LT(std::sqrt(b.P(kPos, kPos)), 0.05);  // the axis is now observed
}

TEST(VisualUpdate, EstimatesTheExposureOfABrighterImage) {
  VisualUpdate v = mapped_room();
  const RenderOut img = render(room_scene(), rig_intrinsics(), camera_pose(kCur), 1.3);
  NavState prior = kCur;
  prior.p_world_imu += Vec3(0.01, 0.01, -0.01);
  Belief b{prior, prior_cov(0.3 * kDeg, Vec3::Constant(0.03), 0.3)};
  const VisualUpdateStats st = v.update(img.image, b);
  ASSERT_TRUE(st.applied) << int(st.outcome);
  EXPECT_NEAR(b.x.inv_exposure, 1.0 / 1.3, 0.03 / 1.3);
  EXPECT_LT(pos_err(b.x, kCur), 3e-3);
  EXPECT_LT(st.outliers, st.visible / 20 + 1);
}

TEST(VisualUpdate, IgnoresTheExposureWhenDisabled) {
  VisualConfig cfg;
  cfg.estimate_exposure = false;
  VisualUpdate v = mapped_room(cfg);
  Belief b{kCur, prior_cov(0.3 * kDeg, Vec3::Constant(0.03), 0.3)};
  b.x.p_world_imu.x() += 0.01;
  const VisualUpdateStats st = v.update(room_current().image, b);
  ASSERT_TRUE(st.applied);
  EXPECT_DOUBLE_EQ(b.x.inv_exposure, 1.0);
  EXPECT_LT(pos_err(b.x, kCur), 2e-3);
}

namespace {

// Map points whose true projection at kCur lies behind `occ` with a ≥ 6 px margin.
std::vector<std::size_t> hidden_points(const VisualUpdate& v, const cv::Mat& depth) {
  std::vector<std::size_t> out;
  const core::SE3 T_cw = v.camera().T_camera_world(kCur);
  for (std::size_t i = 0; i < v.map().size(); ++i) {
    const Vec3 p_c = T_cw * v.map().points()[i].p_world;
    if (p_c.z() <= 0) continue;
    const Eigen::Vector2d u = v.camera().project(p_c);
    bool all = true;
    for (int dy = -6; dy <= 6 && all; dy += 6)
      for (int dx = -6; dx <= 6 && all; dx += 6) {
        const int x = int(std::lround(u.x())) + dx, y = int(std::lround(u.y())) + dy;
        all = x >= 0 && y >= 0 && x < depth.cols && y < depth.rows && depth.at<float>(y, x) > 0 &&
              depth.at<float>(y, x) < p_c.z() - 0.3;
      }
    if (all) out.push_back(i);
  }
  return out;
}

Scene room_with_occluder() {
  Scene s = room_scene();
  s.rects.push_back(wall_x(1.6, -0.1, 0.5, -0.3, 0.2, 99));  // in front, not in the map
  return s;
}

}  // namespace

TEST(VisualUpdate, RejectsPointsHiddenByAnUnmappedOccluder) {
  // The scene's contrast is moderate: the threshold FAST-LIVO suggests for darker scenes.
  VisualConfig cfg;
  cfg.outlier_threshold = 300;
  VisualUpdate v = mapped_room(cfg);
  const RenderOut img = render(room_with_occluder(), rig_intrinsics(), camera_pose(kCur));
  const std::vector<std::size_t> hidden = hidden_points(v, img.depth);
  ASSERT_GE(hidden.size(), 5u);
  NavState prior = kCur;
  prior.p_world_imu += Vec3(0.015, -0.01, 0.01);
  prior.R_world_imu = prior.R_world_imu.boxplus(Vec3(0, 0.2 * kDeg, 0));
  Belief b{prior, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
  const VisualUpdateStats st = v.update(img.image, b);  // no depth image: photometric only
  ASSERT_TRUE(st.applied) << int(st.outcome);
  EXPECT_GE(st.outliers, int(hidden.size()));
  for (std::size_t i : hidden)
    EXPECT_FALSE(v.map().points()[i].last_update_inlier) << v.map().points()[i].last_update_error;
  // From 2 cm / 0.2° off to 0.15 mm / 0.001° (measured); 3 mm / 0.05° passed a quarter of the
  // prior's error left.
  EXPECT_LT(pos_err(b.x, kCur), 6e-4);
  EXPECT_LT(rot_err(b.x, kCur), 0.005 * kDeg);
}

TEST(VisualUpdate, DepthImageHidesOccludedPointsBeforeTheUpdate) {
  VisualUpdate v = mapped_room();
  const RenderOut img = render(room_with_occluder(), rig_intrinsics(), camera_pose(kCur));
  const std::size_t hidden = hidden_points(v, img.depth).size();
  Belief b{kCur, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
  const VisualUpdateStats st = v.update(img.image, b, img.depth);
  ASSERT_TRUE(st.applied);
  EXPECT_GE(st.occluded, int(hidden));
  EXPECT_LT(pos_err(b.x, kCur), 1e-3);
}

TEST(VisualUpdate, NeverAppliesOnDegenerateInput) {
  const Belief b0{kCur, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
  VisualUpdate empty({}, rig_intrinsics(), rig_T_imu_camera());
  Belief b = b0;
  EXPECT_EQ(empty.update(room_current().image, b).outcome, VisualOutcome::kEmptyMap);
  EXPECT_EQ(empty.update(cv::Mat(), b).outcome, VisualOutcome::kNoImage);
  VisualUpdate v = mapped_room();
  EXPECT_EQ(v.update(cv::Mat(), b).outcome, VisualOutcome::kNoImage);
  EXPECT_EQ(v.update(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), b).outcome,
            VisualOutcome::kNoImage);  // wrong size
  EXPECT_EQ(v.update(cv::Mat(480, 640, CV_16UC1, cv::Scalar(0)), b).outcome,
            VisualOutcome::kNoImage);  // unsupported type
  // Turned around: every map point is behind the camera.
  Belief back = b0;
  back.x.R_world_imu = core::SO3::exp(Vec3(0, 0, M_PI));
  EXPECT_EQ(v.update(room_current().image, back).outcome, VisualOutcome::kTooFewPoints);
  // A uniform image: patches without gradient give no usable equations or huge errors.
  Belief flat = b0;
  const VisualUpdateStats st = v.update(cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)), flat);
  EXPECT_NE(st.outcome, VisualOutcome::kSolveFailed);
  EXPECT_LT(pos_err(flat.x, kCur), 1e-6);  // no gradient: no pose information
  EXPECT_EQ((b.x.p_world_imu - b0.x.p_world_imu).norm(), 0.0);
  EXPECT_EQ((back.x.p_world_imu - b0.x.p_world_imu).norm(), 0.0);
  // add_frame with nothing still ends the frame.
  const std::int64_t f = v.map().frame_index();
  v.add_frame(cv::Mat(), kCur, {});
  EXPECT_EQ(v.map().frame_index(), f + 1);
}

TEST(VisualUpdate, TimingForAThousandPoints) {
  VisualConfig cfg;
  cfg.grid_cell_px = 16;
  cfg.max_new_points_per_frame = 1200;
  cfg.min_shi_tomasi = 5;
  const Scene scene = room_scene();
  VisualUpdate v(cfg, rig_intrinsics(), rig_T_imu_camera());
  const RenderOut ref = render(scene, rig_intrinsics(), camera_pose(kRef));
  v.add_frame(ref.image, kRef, surface_points(scene, rig_intrinsics(), camera_pose(kRef), 2));
  ASSERT_GT(v.map().size(), 800u);
  NavState prior = kCur;
  prior.p_world_imu += Vec3(0.01, -0.01, 0.01);
  double best_ms = 1e9;
  VisualUpdateStats st;
  for (int rep = 0; rep < 3; ++rep) {
    Belief b{prior, prior_cov(0.3 * kDeg, Vec3::Constant(0.03), 0.05)};
    const auto t0 = std::chrono::steady_clock::now();
    st = v.update(room_current().image, b);
    const auto t1 = std::chrono::steady_clock::now();
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
    ASSERT_TRUE(st.applied);
    EXPECT_LT(pos_err(b.x, kCur), 2e-3);
  }
  std::printf("[ visual  ] update: %zu map points, %d used, %d iterations, %.2f ms (best of 3)\n",
              v.map().size(), st.used, st.iterations, best_ms);
  // Time is printed, not asserted: speed is judged by benchmarks (machines here are shared).
}

TEST(VisualUpdate, AcceptsRgbImagesAsTheirGrayValues) {
  cv::Mat rgb;
  cv::cvtColor(room_current().image, rgb, cv::COLOR_GRAY2RGB);
  NavState prior = kCur;
  prior.p_world_imu.y() += 0.02;
  Belief a{prior, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)}, b = a;
  VisualUpdate va = mapped_room(), vb = mapped_room();
  ASSERT_TRUE(va.update(room_current().image, a).applied);
  ASSERT_TRUE(vb.update(rgb, b).applied);
  EXPECT_LT(pos_err(a.x, b.x), 1e-9);
  EXPECT_LT(pos_err(b.x, kCur), 1e-3);
}

TEST(VisualUpdate, WarpsReferencesAcrossALargeScaleChange) {
  // 1.2 m towards the 5 m wall: its patches grow by 1.3×, beyond a fixed 8×8 grid.
  const NavState cur = state_at(Vec3(1.2, 0.05, 0.0), Vec3(0, 0, 0.02));
  VisualUpdate v = mapped_room();
  const RenderOut img = render(room_scene(), rig_intrinsics(), camera_pose(cur));
  NavState prior = cur;
  prior.p_world_imu += Vec3(0.02, -0.015, 0.01);
  Belief b{prior, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
  const VisualUpdateStats st = v.update(img.image, b);
  ASSERT_TRUE(st.applied) << int(st.outcome);
  EXPECT_GT(st.used, 60);
  EXPECT_LT(pos_err(b.x, cur), 2e-3);
  EXPECT_LT(rot_err(b.x, cur), 0.03 * kDeg);
}
