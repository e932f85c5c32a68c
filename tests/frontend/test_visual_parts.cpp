// The pieces of the visual update: configuration, pyramid and patch sampling, the pixel
// Jacobian, and the reduction of a patch's rows for the IESKF.
#include <gtest/gtest.h>

#include <random>

#include "core/config_node.hpp"
#include "core/error.hpp"
#include "frontend/visual/patch_equations.hpp"
#include "frontend/visual/visual_update.hpp"
#include "visual_test_scene.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using namespace rmgs::frontend::visual_test;

TEST(VisualConfig, ParsesValidatesAndRejectsUnknownKeys) {
  const auto node = [](const std::string& y) { return core::ConfigNode::from_string(y, "<test>"); };
  const VisualConfig d = parse_visual_config(node("{}"));
  EXPECT_EQ(d.pyramid_levels, 4);
  EXPECT_EQ(d.img_point_cov, 1600);
  EXPECT_NO_THROW(validate(d));
  const VisualConfig c =
      parse_visual_config(node("pyramid_levels: 3\nimg_point_cov: 50\nestimate_exposure: false"));
  EXPECT_EQ(c.pyramid_levels, 3);
  EXPECT_EQ(c.img_point_cov, 50);
  EXPECT_FALSE(c.estimate_exposure);
  EXPECT_THROW(parse_visual_config(node("pyramid_level: 3")), core::ConfigError);
  EXPECT_THROW(parse_visual_config(node("pyramid_levels: 9")), core::ConfigError);
  EXPECT_THROW(parse_visual_config(node("img_point_cov: -1")), core::ConfigError);
  // A user's YAML: a negative limit, text where a number belongs, a non-finite settle time.
  EXPECT_THROW(parse_visual_config(node("max_correction_nis: -1")), core::ConfigError);
  EXPECT_THROW(parse_visual_config(node("max_correction_nis: strict")), core::ConfigError);
  EXPECT_THROW(parse_visual_config(node("calibration: {settle_s: .nan}")), core::ConfigError);
  EXPECT_THROW(parse_visual_config(node("calibration: {settle_s: .inf}")), core::ConfigError);
  VisualConfig bad;
  bad.grid_cell_px = 2;
  EXPECT_THROW(validate(bad), std::invalid_argument);
  EXPECT_THROW(VisualMap{bad}, std::invalid_argument);
}

TEST(ImagePyramid, BoxLevelsAndLevelCoordinatesAgree) {
  // A linear ramp: the mean of a patch is the ramp at the patch centre on every level.
  cv::Mat img(240, 320, CV_32FC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<float>(y, x) = 0.3f * x + 0.2f * y + 10;
  ImagePyramid pyr;
  pyr.build(img, 4);
  ASSERT_EQ(pyr.levels(), 4);
  EXPECT_EQ(pyr.level(3).cols, 40);
  EXPECT_EQ(pyr.level(3).rows, 30);
  const Eigen::Vector2d u0(150.3, 101.7);
  for (int l = 0; l < 4; ++l) {
    const Eigen::Vector2d ul = to_level(u0, l);
    float p[kPatchArea], I[kPatchArea], gx[kPatchArea], gy[kPatchArea];
    ASSERT_TRUE(sample_patch(pyr.level(l), ul.x(), ul.y(), p));
    ASSERT_TRUE(sample_patch_gradients(pyr.level(l), ul.x(), ul.y(), I, gx, gy));
    double mean = 0;
    for (float v : p)
      mean += v / kPatchArea;
    EXPECT_NEAR(mean, 0.3 * u0.x() + 0.2 * u0.y() + 10, 1e-3) << l;
    EXPECT_NEAR(gx[10], 0.3 * (1 << l), 1e-3);  // intensity per level pixel
    EXPECT_NEAR(gy[50], 0.2 * (1 << l), 1e-3);
    EXPECT_FLOAT_EQ(I[20], p[20]);
  }
  // Patches at the border do not fit; a tiny image gets fewer levels.
  float p[kPatchArea];
  EXPECT_FALSE(sample_patch(pyr.level(0), 3.0, 100.0, p));
  EXPECT_FALSE(sample_patch(pyr.level(0), 100.0, 235.0, p));
  EXPECT_TRUE(patch_fits(pyr.level(0), 5.0, 5.0));
  EXPECT_FALSE(patch_fits(pyr.level(0), 4.4, 5.0));
  pyr.build(cv::Mat(40, 40, CV_8UC1, cv::Scalar(7)), 4);
  EXPECT_EQ(pyr.levels(), 2);
  EXPECT_THROW(pyr.build(cv::Mat(), 4), std::invalid_argument);
  EXPECT_THROW(pyr.build(cv::Mat(10, 10, CV_8UC3), 4), std::invalid_argument);
}

TEST(ImagePyramid, ShiTomasiFavoursCornersOverEdgesAndFlats) {
  cv::Mat img(40, 40, CV_32FC1, cv::Scalar(50));
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x)
      if (x >= 20 && y >= 20) img.at<float>(y, x) = 150;  // a corner at (20, 20)
  EXPECT_EQ(shi_tomasi_score(img, 5, 5), 0.0);
  EXPECT_NEAR(shi_tomasi_score(img, 20, 30), 0.0, 1e-9);  // on the straight edge
  EXPECT_GT(shi_tomasi_score(img, 20, 20), 100.0);
  EXPECT_EQ(shi_tomasi_score(img, 1, 20), 0.0);  // window leaves the image
}

TEST(PinholeCamera, PoseJacobianMatchesFiniteDifferences) {
  const PinholeCamera cam(rig_intrinsics(), rig_T_imu_camera());
  const NavState x = state_at(Vec3(0.4, -0.2, 0.1), Vec3(0.1, -0.2, 0.3));
  const Vec3 p_w = camera_pose(x) * Vec3(0.5, -0.3, 3.0);
  const auto pixel = [&](const NavState& s) { return cam.project(cam.T_camera_world(s) * p_w); };
  const core::Mat3 R_iw = x.R_world_imu.matrix().transpose();
  const Vec3 p_i = R_iw * (p_w - x.p_world_imu);
  const Vec3 p_c = cam.T_camera_imu() * p_i;
  const Mat26 J = cam.pose_jacobian(p_i, p_c, cam.T_camera_imu().rotation().matrix() * R_iw);
  EXPECT_NEAR((pixel(x) - cam.project(p_c)).norm(), 0, 1e-9);
  for (int k = 0; k < 6; ++k) {
    StateVec d = StateVec::Zero();
    const double h = 1e-6;
    d(k) = h;
    const Eigen::Vector2d num = (pixel(x.boxplus(d)) - pixel(x.boxplus(-d))) / (2 * h);
    EXPECT_NEAR((num - J.col(k)).norm(), 0, 1e-4 * (1 + num.norm())) << k;
  }
  EXPECT_THROW(PinholeCamera(sensors::CameraIntrinsics{}, core::SE3()), std::invalid_argument);
}

TEST(PatchEquations, ReducedRowsEqualThePixelRows) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  Mat26 J;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 6; ++k)
      J(i, k) = 100 * g(rng);
  for (bool expo : {true, false}) {
    NormalEquations direct, reduced;
    PatchSystem s;
    for (int q = 0; q < kPatchArea; ++q) {
      const double ax = 20 * g(rng), ay = 20 * g(rng), ae = 100 + 30 * g(rng);
      const double r = 5 * g(rng), w = 0.01 * (1 + 0.5 * std::abs(g(rng)));
      direct.add(ax * J.row(0) + ay * J.row(1), r, w, expo ? ae : 0.0);
      s.add(ax, ay, ae, r, w);
    }
    EXPECT_EQ(add_patch_rows(s, J, expo, &reduced), expo ? 3 : 2);
    EXPECT_LT((direct.A - reduced.A).norm(), 1e-9 * direct.A.norm());
    EXPECT_LT((direct.b - reduced.b).norm(), 1e-9 * direct.b.norm());
    EXPECT_EQ(direct.rows, reduced.rows);
    EXPECT_NEAR(direct.weighted_sq, reduced.weighted_sq, 1e-9 * direct.weighted_sq);
  }
  // A flat patch: exposure information only.
  NormalEquations eq;
  PatchSystem flat;
  for (int q = 0; q < kPatchArea; ++q)
    flat.add(0, 0, 80, 3, 0.01);
  EXPECT_EQ(add_patch_rows(flat, J, true, &eq), 1);
  EXPECT_EQ((eq.A.topLeftCorner<6, 6>().norm()), 0.0);
  EXPECT_NEAR(eq.A(kExpo, kExpo), kPatchArea * 0.01 * 80 * 80, 1e-6);
}
