#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sim/camera_renderer.hpp"

namespace rmgs::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// A Livox Avia-like camera at 640 x 512 (FAST-LIVO2's Avia camera scaled by 1/2).
sensors::CameraIntrinsics avia_camera() {
  return {640, 512, 646.8, 646.4, 313.4, 261.0, {-0.0768, 0.0982, 0.0012, 0.0007, 0.0}};
}

sensors::CameraIntrinsics wide_camera() {
  return {640, 512, 646.8, 646.4, 313.4, 261.0, {-0.31, 0.12, -0.0011, 0.0008, -0.02}};
}

// Camera at `position` looking along world +x, image x towards world -y, image y down.
core::SE3 looking_along_x(const Vector3d& position) {
  Eigen::Matrix3d R;
  R.col(0) = -Vector3d::UnitY();
  R.col(1) = -Vector3d::UnitZ();
  R.col(2) = Vector3d::UnitX();
  return core::SE3(core::SO3::from_matrix(R), position);
}

TEST(CameraRenderer, ProjectMatchesOpenCvProjectPoints) {
  // Reference pixels from cv::projectPoints (OpenCV 4.6, rvec = tvec = 0) with the same
  // intrinsics; the test binary does not link calib3d, so they are recorded here.
  const Vector3d points[] = {{0.3, -0.2, 2.0},    {-1.5, 1.1, 3.0}, {2.0, 1.5, 2.5},
                             {-0.01, 0.02, 10.0}, {4.0, -3.0, 5.0}, {0.0, 0.0, 1.0}};
  const Vector2d avia[] = {
      {410.19970545822497, 196.54178553680001}, {-5.0293943828148144, 494.79624849993746},
      {843.69062240000005, 658.90832640000008}, {312.7532003130496, 262.29280777748795},
      {842.2003952, -134.23998720000014},       {313.39999999999998, 261}};
  const Vector2d wide[] = {
      {409.51620017470623, 196.9502560594},      {23.89240105850206, 473.04671075089675},
      {722.67434240000011, 566.66704640000012},  {312.75320747053803, 262.2927866841639},
      {724.04038400000002, -47.113024000000053}, {313.39999999999998, 261}};
  Scene scene;
  const RayCaster caster(scene);
  const CameraRenderer a(caster, avia_camera()), w(caster, wide_camera());
  for (int i = 0; i < 6; ++i) {
    Vector2d px;
    ASSERT_TRUE(a.project(points[i], px));
    EXPECT_LT((px - avia[i]).norm(), 1e-6) << i;
    ASSERT_TRUE(w.project(points[i], px));
    EXPECT_LT((px - wide[i]).norm(), 1e-6) << i;
  }
  Vector2d px;
  EXPECT_FALSE(a.project({0.0, 0.0, -1.0}, px));
}

TEST(CameraRenderer, PixelRaysReprojectOntoTheirPixels) {
  Scene scene;
  const RayCaster caster(scene);
  for (const auto& K : {avia_camera(), wide_camera()}) {
    const CameraRenderer cam(caster, K, 2);
    double worst = 0;
    for (int row = 0; row < static_cast<int>(K.height); row += 7) {
      for (int col = 0; col < static_cast<int>(K.width); col += 5) {
        const Eigen::Vector3f& ray = cam.pixel_ray(col, row);
        ASSERT_NEAR(ray.norm(), 1.0f, 1e-5f) << col << "," << row;
        Vector2d px;
        ASSERT_TRUE(cam.project(ray.cast<double>(), px));
        worst = std::max(worst, (px - Vector2d(col, row)).norm());
        Vector3d exact;  // the double-precision ray reprojects to round-off
        ASSERT_TRUE(cam.unproject(Vector2d(col + 0.3, row - 0.2), exact));
        ASSERT_TRUE(cam.project(exact, px));
        EXPECT_LT((px - Vector2d(col + 0.3, row - 0.2)).norm(), 1e-6);
      }
    }
    EXPECT_LT(worst, 1e-3);  // float storage of the ray dominates
  }
}

TEST(CameraRenderer, RejectsBadIntrinsics) {
  Scene scene;
  const RayCaster caster(scene);
  sensors::CameraIntrinsics K = avia_camera();
  K.fx = 0;
  EXPECT_THROW(CameraRenderer(caster, K), std::invalid_argument);
  EXPECT_THROW(CameraRenderer(caster, avia_camera(), 0), std::invalid_argument);
}

// A small bright plate facing the camera over a black background appears where project()
// puts its centre, and the depth image holds its z-depth.
TEST(CameraRenderer, BrightPlateAppearsAtProjectedPixel) {
  Scene scene;
  Material white;
  white.kind = SurfaceKind::kClutter;
  white.base_rgb = Eigen::Vector3f::Constant(1.0f);
  const std::uint32_t m = scene.add_material(white);
  const core::SE3 T_wc = looking_along_x({0.0, 0.0, 1.5});
  const Vector3d p_cam(0.8, -0.5, 10.0);  // right of and above the optical axis
  const Vector3d p_w = T_wc * p_cam;
  scene.add_box({p_w.x(), p_w.y(), p_w.z() - 0.2}, {0.01, 0.4, 0.4}, 0.0, m);
  const RayCaster caster(scene);
  ShadingParams shading;
  shading.sky_brightness = 0;
  shading.ambient = 1;
  shading.sun_intensity = 0;
  for (const int ss : {1, 2}) {
    const CameraRenderer cam(caster, avia_camera(), ss);
    cv::Mat depth;
    const cv::Mat img = cam.render(T_wc, shading, &depth);
    ASSERT_EQ(img.type(), CV_8UC3);
    cv::Mat gray;
    cv::cvtColor(img, gray, cv::COLOR_RGB2GRAY);
    const cv::Moments mo = cv::moments(gray > 0, true);  // binary: texture must not bias it
    ASSERT_GT(mo.m00, 0);
    Vector2d expected;
    ASSERT_TRUE(cam.project(p_cam - Vector3d(0, 0, 0.005), expected));
    // The plate spans ~26 px; its image centroid sits on the projected centre (within the
    // half-pixel quantization of a binary mask without supersampling).
    const double tol = ss == 1 ? 0.6 : 0.3;
    EXPECT_NEAR(mo.m10 / mo.m00, expected.x(), tol) << "ss=" << ss;
    EXPECT_NEAR(mo.m01 / mo.m00, expected.y(), tol) << "ss=" << ss;
    const int u = static_cast<int>(std::lround(expected.x()));
    const int v = static_cast<int>(std::lround(expected.y()));
    EXPECT_NEAR(depth.at<float>(v, u), 10.0 - 0.005, 1e-3);
    EXPECT_EQ(depth.at<float>(10, 10), 0.0f);
    EXPECT_EQ(gray.at<std::uint8_t>(10, 10), 0);
  }
}

TEST(CameraRenderer, CampusImageIsTextured) {
  CampusLayout layout;
  layout.road_centerline = rounded_rectangle_centerline(180.0, 120.0, 25.0, 2.0);
  layout.seed = 4;
  const Scene scene = build_campus(layout);
  const RayCaster caster(scene);
  const CameraRenderer cam(caster, avia_camera());
  const RoadCenterline road(layout.road_centerline);
  for (const double s : {20.0, 150.0, 320.0}) {
    const auto c = road.at(s);
    Eigen::Matrix3d R;
    R.col(0) = -Vector3d(c.left.x(), c.left.y(), 0);
    R.col(1) = -Vector3d::UnitZ();
    R.col(2) = Vector3d(c.tangent.x(), c.tangent.y(), 0);
    const core::SE3 T(core::SO3::from_matrix(R), Vector3d(c.point.x(), c.point.y(), 1.6));
    const cv::Mat img = cam.render(T, ShadingParams{});
    cv::Mat gray, gx, gy;
    cv::cvtColor(img, gray, cv::COLOR_RGB2GRAY);
    cv::Scalar mean, stddev;
    cv::meanStdDev(gray, mean, stddev);
    EXPECT_GT(stddev[0], 20.0) << "s=" << s;
    EXPECT_GT(mean[0], 40.0);
    EXPECT_LT(mean[0], 220.0);
    // Photometric tracking needs gradients below the horizon, not only at object edges.
    cv::Sobel(gray, gx, CV_32F, 1, 0);
    cv::Sobel(gray, gy, CV_32F, 0, 1);
    cv::Mat mag;
    cv::magnitude(gx, gy, mag);
    const cv::Mat lower = mag(cv::Rect(0, 300, 640, 212));
    EXPECT_GT(cv::countNonZero(lower > 8.0f), 640 * 212 / 4) << "s=" << s;
  }
}

}  // namespace
}  // namespace rmgs::sim
