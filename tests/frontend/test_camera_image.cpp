// Camera images in the front-end: decoding with clear errors, undistortion, the LiDAR depth
// image and point colours.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.hpp"
#include "frontend/camera_image.hpp"

namespace rmgs::frontend {
namespace {

sensors::CameraIntrinsics intrinsics(std::uint32_t w, std::uint32_t h) {
  sensors::CameraIntrinsics K;
  K.width = w;
  K.height = h;
  K.fx = K.fy = 50;
  K.cx = (w - 1) / 2.0;
  K.cy = (h - 1) / 2.0;
  return K;
}

sensors::CameraImage rgb8(std::uint32_t w, std::uint32_t h, std::uint8_t r, std::uint8_t g,
                          std::uint8_t b) {
  sensors::CameraImage im;
  im.encoding = sensors::ImageEncoding::kRgb8;
  im.width = w;
  im.height = h;
  for (std::uint32_t i = 0; i < w * h; ++i)
    im.data.insert(im.data.end(), {r, g, b});
  return im;
}

TEST(CameraImage, DecodesRawAndJpegAndRejectsBadInput) {
  const auto K = intrinsics(40, 30);
  const ImageUndistorter und(K);
  EXPECT_TRUE(und.identity());
  const cv::Mat raw = und.rgb(rgb8(40, 30, 200, 100, 50));
  ASSERT_EQ(raw.type(), CV_8UC3);
  EXPECT_EQ(raw.at<cv::Vec3b>(10, 10), cv::Vec3b(200, 100, 50));  // RGB order kept

  // A JPEG of a BGR Mat comes back in RGB order.
  cv::Mat bgr(30, 40, CV_8UC3, cv::Scalar(50, 100, 200));
  std::vector<std::uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpg));
  sensors::CameraImage im;
  im.encoding = sensors::ImageEncoding::kJpeg;
  im.data = jpg;
  const cv::Mat dec = und.rgb(im);
  EXPECT_NEAR(dec.at<cv::Vec3b>(15, 20)[0], 200, 3);
  EXPECT_NEAR(dec.at<cv::Vec3b>(15, 20)[2], 50, 3);

  sensors::CameraImage broken = im;
  broken.data.resize(10);
  EXPECT_THROW(und.rgb(broken), core::InputError);
  EXPECT_THROW(und.rgb(rgb8(20, 30, 0, 0, 0)), core::InputError);  // size differs from K
  sensors::CameraImage short_raw = rgb8(40, 30, 0, 0, 0);
  short_raw.data.pop_back();
  EXPECT_THROW(und.rgb(short_raw), core::InputError);
}

TEST(CameraImage, UndistortionMovesPixelsOnlyWithDistortion) {
  auto K = intrinsics(64, 48);
  K.distortion = {-0.3, 0.1, 0, 0, 0};
  const ImageUndistorter und(K);
  EXPECT_FALSE(und.identity());
  // A uniform image stays uniform in the middle (remap of a constant).
  const cv::Mat out = und.rgb(rgb8(64, 48, 90, 90, 90));
  EXPECT_EQ(out.at<cv::Vec3b>(24, 32), cv::Vec3b(90, 90, 90));
}

TEST(CameraImage, DepthImageKeepsTheNearestReturnAndColoursSkipOccludedPoints) {
  const auto K = intrinsics(40, 30);
  const core::SE3 T_cw;  // camera at the world origin, looking along +z
  // Two points on the same pixel ray (the principal point) at 2 m and 5 m, one off-image.
  const std::vector<core::Vec3> pts = {{0, 0, 5}, {0, 0, 2}, {100, 0, 1}, {0, 0, -1}};
  const std::vector<float> depth = depth_image(K, T_cw, pts);
  const std::size_t centre = std::size_t(std::lround(K.cy)) * K.width + std::lround(K.cx);
  EXPECT_FLOAT_EQ(depth[centre], 2.f);
  int filled = 0;
  for (float d : depth)
    filled += d > 0;
  EXPECT_EQ(filled, 1);

  cv::Mat rgb(30, 40, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<std::array<std::uint8_t, 3>> colors;
  std::vector<std::uint8_t> colored;
  color_points(rgb, K, T_cw, pts, depth, 0.3, &colors, &colored);
  EXPECT_EQ(colored, (std::vector<std::uint8_t>{0, 1, 0, 0}));  // far one occluded
  EXPECT_EQ(colors[1], (std::array<std::uint8_t, 3>{10, 20, 30}));
}

}  // namespace
}  // namespace rmgs::frontend
