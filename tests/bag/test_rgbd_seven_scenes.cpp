// rmgs-bag from-rgbd on a frame folder in 7-Scenes' shape, written here with OpenCV: depth
// PNGs that mark invalid pixels with 65535 (beside 0), pose files as 7-Scenes writes them
// (tab-separated, three-digit exponents, a trailing tab, CRLF), and no intrinsics file
// (passed with --intrinsics).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bag/bag_reader.hpp"
#include "bag/rgbd_conversion.hpp"
#include "bag_test_util.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 32, kHeight = 24, kFrames = 2;

// 7-Scenes' number format: %.7e with a three-digit exponent ("9.9935108e-001").
std::string seven_scenes_number(double v) {
  char mantissa[32];
  int exponent = 0;
  if (v != 0) {
    exponent = static_cast<int>(std::floor(std::log10(std::abs(v))));
    v /= std::pow(10.0, exponent);
  }
  std::snprintf(mantissa, sizeof mantissa, "%.7fe%c%03d", v, exponent < 0 ? '-' : '+',
                std::abs(exponent));
  return mantissa;
}

core::Mat4 pose_of(int frame) {
  core::Mat4 M = core::Mat4::Identity();
  M.topLeftCorner<3, 3>() = core::SO3::exp(core::Vec3(0.1, -0.2, 0.05 * frame)).matrix();
  M.topRightCorner<3, 1>() = core::Vec3(0.5 * frame, -0.25, 1.5);
  return M;
}

// Depth in mm with both "no depth" marks: 0 on the first row, 65535 on the last column.
cv::Mat depth_image() {
  cv::Mat d(kHeight, kWidth, CV_16UC1, cv::Scalar(1500));
  d.row(0).setTo(0);
  d.col(kWidth - 1).setTo(65535);
  return d;
}

fs::path write_frames() {
  const fs::path dir = test::temp_bag("seq-01");
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int i = 0; i < kFrames; ++i) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "frame-%06d", i);
    const std::string base = (dir / stem).string();
    EXPECT_TRUE(cv::imwrite(base + ".color.png",
                            cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(40, 80, 120 + i))));
    EXPECT_TRUE(cv::imwrite(base + ".depth.png", depth_image()));
    std::ofstream pose(base + ".pose.txt", std::ios::binary);
    const core::Mat4 M = pose_of(i);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c)
        pose << seven_scenes_number(M(r, c)) << '\t';
      pose << "\r\n";
    }
  }
  std::ofstream(dir / "K.txt") << "585\t0\t16\n0\t585\t12\n0\t0\t1\n";
  return dir;
}

TEST(SevenScenesRgbd, InvalidDepthIsDroppedAndPosesAreRead) {
  const fs::path dir = write_frames();
  const fs::path out = dir / "out";
  RgbdConversionOptions o;
  o.intrinsics_path = (dir / "K.txt").string();
  const RgbdConversionResult res = convert_rgbd_folder(dir.string(), out.string(), o);
  ASSERT_EQ(res.stamps.size(), 2u);
  // Valid pixels: every row but the first, every column but the last.
  const std::size_t valid = static_cast<std::size_t>(kHeight - 1) * (kWidth - 1);
  ASSERT_EQ(res.points_per_frame, (std::vector<std::size_t>{valid, valid}));

  DatasetConfig d;
  d.lidar_topic = o.points_topic;
  d.camera_topic = o.image_topic;
  BagReader r(res.bag_path, d);
  while (auto p = r.next())
    if (const auto* scan = std::get_if<sensors::LidarScan>(&*p))
      for (const auto& q : scan->points)
        ASSERT_FLOAT_EQ(q.z, 1.5f);  // nothing at 65.535 m

  const core::Mat4 back = read_rgbd_pose((dir / "frame-000001.pose.txt").string()).matrix();
  EXPECT_LT((back - pose_of(1)).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace rmgs::bag
