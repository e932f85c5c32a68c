// Interop with Debian's python rosbag (python3-rosbag): our bags open there with the exact
// FAST-LIVO2 topics, types and MD5 sums, and bags written there open here.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
// Header-only message traits, for the MD5 sums ROS itself declares.
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Imu.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "bag/bag_reader.hpp"
#include "bag/bag_writer.hpp"
#include "bag/dataset_config.hpp"
#include "bag/livox_custom_msg.hpp"
#include "core/error.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Debian's interpreter, not whatever python3 is first on PATH (it has no rosbag module).
constexpr const char* kPython = "/usr/bin/python3";
const fs::path kScripts = fs::path(RMGS_SOURCE_DIR) / "tests/bag";
constexpr core::TimeNs kT0 = 1700000000'000000000;

bool python_has_rosbag() {
  const std::string cmd = std::string(kPython) + " -c 'import rosbag, genpy' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return "popen failed";
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p))
    out += buf.data();
  const int rc = pclose(p);
  EXPECT_EQ(rc, 0) << cmd << "\n" << out;
  return out;
}

class PythonInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!python_has_rosbag())
      GTEST_SKIP() << kPython << " cannot import rosbag/genpy (install python3-rosbag)";
    dir_ = fs::temp_directory_path() / "rmgs_test_bag";
    fs::create_directories(dir_);
  }

  // Runs tests/bag/SCRIPT ARGS with Debian's Python; its output.
  std::string python(const std::string& script, const std::string& args) const {
    return run(std::string(kPython) + " " + (kScripts / script).string() + " " + args);
  }

  // Writes `scan` with our BagWriter as CustomMsg on /livox/lidar to dir_/`name`, lets SCRIPT
  // rewrite that bag into dir_/`name`.out.bag, and returns the rewritten bag's path.
  fs::path rewritten_scan_bag(const std::string& name, const sensors::LidarScan& scan,
                              const std::string& script) const {
    const fs::path src = dir_ / name, dst = dir_ / (name + ".out.bag");
    {
      BagWriter w(src.string(), lidar_only());
      w.write(scan);
    }
    python(script, src.string() + " " + dst.string());
    return dst;
  }

  static DatasetConfig lidar_only() {
    DatasetConfig d;
    d.lidar_topic = "/livox/lidar";
    return d;
  }

  fs::path dir_;
};

TEST_F(PythonInterop, PythonRosbagReadsOurFastLivo2Bag) {
  const auto dataset = load_dataset_config(
      (fs::path(RMGS_SOURCE_DIR) / "config/datasets/fast_livo2_avia.yaml").string());
  const auto path = dir_ / "python_interop.bag";
  {
    BagWriter w(path.string(), dataset, BagCompression::kLz4);
    sensors::ImuSample s;
    s.stamp = kT0;
    s.accel = {0.1, 0.2, 1.0};
    s.unit = sensors::AccelUnit::kG;
    w.write(s);
    sensors::LidarScan scan;
    scan.stamp = kT0 + 1000;
    for (int i = 0; i < 3; ++i) {
      sensors::LidarPoint p;
      p.x = 1.5f * i;
      p.y = 2.0f;
      p.z = -0.5f;
      p.intensity = 100.0f + i;
      p.offset_ns = 1000u * i;
      p.tag = 0x10;
      p.ring = 5;
      scan.points.push_back(p);
    }
    w.write(scan);
    sensors::CameraImage img;
    img.stamp = kT0 + 2000;
    img.encoding = sensors::ImageEncoding::kJpeg;
    img.data = {0xFF, 0xD8, 0xFF, 0xD9};
    w.write(img);
  }
  const std::string out = python("inspect_bag.py", path.string());
  EXPECT_THAT(out, HasSubstr("topic /livox/lidar livox_ros_driver/CustomMsg 1\n"));
  EXPECT_THAT(out, HasSubstr("topic /livox/imu sensor_msgs/Imu 1\n"));
  EXPECT_THAT(out,
              HasSubstr("topic /left_camera/image/compressed sensor_msgs/CompressedImage 1\n"));
  // Declared MD5, then the MD5 genpy computes from the stored definition text: equal.
  EXPECT_THAT(out,
              HasSubstr("md5 /livox/lidar livox_ros_driver/CustomMsg "
                        "e4d6829bdfe657cb6c21a746c86b21a6 e4d6829bdfe657cb6c21a746c86b21a6\n"));
  const std::string imu_md5 = ros::message_traits::MD5Sum<sensor_msgs::Imu>::value();
  const std::string jpeg_md5 = ros::message_traits::MD5Sum<sensor_msgs::CompressedImage>::value();
  EXPECT_EQ(imu_md5, "6a62c6daae103f4ff57a132d6f95cec2");
  EXPECT_THAT(out, HasSubstr("md5 /livox/imu sensor_msgs/Imu " + imu_md5 + " " + imu_md5 + "\n"));
  EXPECT_THAT(out, HasSubstr("md5 /left_camera/image/compressed sensor_msgs/CompressedImage " +
                             jpeg_md5 + " " + jpeg_md5 + "\n"));
  EXPECT_THAT(out, HasSubstr("custom /livox/lidar 1700000000000001000 3 3 1700000000000001000\n"));
  EXPECT_THAT(out, HasSubstr("point 2000 3.000 2.000 -0.500 102 16 5\n"));
  EXPECT_THAT(out, HasSubstr("imu /livox/imu 1700000000000000000 0.100000 0.200000 1.000000\n"));
  EXPECT_THAT(out,
              HasSubstr("compressed /left_camera/image/compressed 1700000000000002000 jpeg 4\n"));
}

TEST_F(PythonInterop, CustomMsgWrittenByPythonWithZeroTimebaseUsesTheHeaderStamp) {
  sensors::LidarScan scan;
  scan.stamp = kT0;
  scan.points.resize(7);
  scan.points[6].offset_ns = 123;
  const fs::path dst = rewritten_scan_bag("python_custom.bag", scan, "rewrite_custom_msg.py");
  const DatasetConfig d = lidar_only();
  BagReader r(dst.string(), d);
  auto p = r.next();
  ASSERT_TRUE(p && std::holds_alternative<sensors::LidarScan>(*p));
  const auto& got = std::get<sensors::LidarScan>(*p);
  EXPECT_EQ(got.stamp, kT0 + 1'000'000);
  ASSERT_EQ(got.points.size(), 7u);
  EXPECT_EQ(got.points[6].offset_ns, 123u);
}

// Livox ROS Driver 2 records the same CustomMsg as livox_ros_driver2/CustomMsg.
TEST_F(PythonInterop, CustomMsgUnderTheDriver2NameIsRead) {
  sensors::LidarScan scan;
  scan.stamp = kT0;
  scan.points.resize(5);
  scan.points[4].x = 2.5f;
  scan.points[4].offset_ns = 4000;
  const fs::path dst = rewritten_scan_bag("driver1.bag", scan, "rename_to_driver2.py");
  DatasetConfig d = lidar_only();
  // genpy's MD5 of the driver2-named definition is driver 1's: the package name is not hashed.
  const std::string md5 = ros::message_traits::MD5Sum<livox_ros_driver::CustomMsg>::value();
  const std::string seen = python("inspect_bag.py", dst.string());
  EXPECT_THAT(seen, HasSubstr("topic /livox/lidar livox_ros_driver2/CustomMsg 1\n"));
  EXPECT_THAT(seen, HasSubstr("md5 /livox/lidar livox_ros_driver2/CustomMsg " + md5 + " " + md5));
  for (const char* type : {"auto", kCustomMsg2Type}) {
    SCOPED_TRACE(type);
    d.lidar_type = type;
    BagReader r(dst.string(), d);
    auto p = r.next();
    ASSERT_TRUE(p && std::holds_alternative<sensors::LidarScan>(*p));
    const auto& got = std::get<sensors::LidarScan>(*p);
    EXPECT_EQ(got.stamp, kT0);
    ASSERT_EQ(got.points.size(), 5u);
    EXPECT_EQ(got.points[4].x, 2.5f);
    EXPECT_EQ(got.points[4].offset_ns, 4000u);
  }
  d.lidar_type = kCustomMsgType;  // the config names the other package: a clear mismatch
  try {
    BagReader r(dst.string(), d);
    ADD_FAILURE() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("has type livox_ros_driver2/CustomMsg but the dataset config "
                                    "says livox_ros_driver/CustomMsg"));
  }
}

TEST_F(PythonInterop, WeReadPointCloud2AndPaddedImagesWrittenByPython) {
  const auto path = dir_ / "python_written.bag";
  python("write_test_bag.py", path.string());
  DatasetConfig d;
  d.lidar_topic = "/points";
  d.imu_topic = "/imu";
  d.camera_topic = "/image";
  d.imu_accel_unit = sensors::AccelUnit::kMetersPerSecond2;
  BagReader r(path.string(), d);
  ASSERT_EQ(r.message_count(), 3u);
  auto imu = r.next();
  ASSERT_TRUE(imu && std::holds_alternative<sensors::ImuSample>(*imu));
  EXPECT_DOUBLE_EQ(std::get<sensors::ImuSample>(*imu).accel.z(), 9.81);

  // Recorded after the image but stamped before it: the reorder window puts it first.
  auto lidar = r.next();
  ASSERT_TRUE(lidar && std::holds_alternative<sensors::LidarScan>(*lidar));
  const auto& scan = std::get<sensors::LidarScan>(*lidar);
  // float32 seconds relative to the header stamp, earliest -0.05 s: the scan starts there.
  const core::TimeNs header = 1700000000'500000000;
  EXPECT_NEAR(static_cast<double>(scan.stamp - (header - 50'000'000)), 0.0, 10.0);
  EXPECT_EQ(scan.frame_id, "velodyne");
  ASSERT_EQ(scan.points.size(), 3u);  // the NaN point is dropped
  EXPECT_EQ(scan.points[0].offset_ns, 0u);
  EXPECT_NEAR(scan.points[1].offset_ns, 50e6, 10.0);
  EXPECT_NEAR(scan.points[2].offset_ns, 100e6, 10.0);
  EXPECT_EQ(scan.points[2].x, 7.0f);
  EXPECT_EQ(scan.points[2].intensity, 30.0f);
  EXPECT_EQ(scan.points[2].ring, 15);

  auto image = r.next();
  ASSERT_TRUE(image && std::holds_alternative<sensors::CameraImage>(*image));
  const auto& img = std::get<sensors::CameraImage>(*image);
  EXPECT_EQ(img.encoding, sensors::ImageEncoding::kMono8);
  EXPECT_EQ(img.width, 3u);
  EXPECT_EQ(img.height, 2u);
  EXPECT_EQ(img.data, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6}));  // padding removed
  EXPECT_FALSE(r.next().has_value());
}

// A recording as Python rosbag writes one, chunks compressed (bz2, lz4) or not and spread
// over a dozen chunks: Ouster-style clouds, 100 Hz IMU, image_transport's PNG format string.
TEST_F(PythonInterop, WeReadCompressedRecordingsWrittenByPython) {
  for (const char* compression : {"bz2", "lz4", "none"}) {
    SCOPED_TRACE(compression);
    const auto path = dir_ / (std::string("python_") + compression + ".bag");
    python("write_compressed_bag.py", path.string() + " " + compression);
    DatasetConfig d;
    d.lidar_topic = "/os_cloud_node/points";
    d.imu_topic = "/os_cloud_node/imu";
    d.camera_topic = "/camera/image_raw/compressed";
    d.imu_accel_unit = sensors::AccelUnit::kMetersPerSecond2;
    BagReader r(path.string(), d);
    ASSERT_EQ(r.message_count(), 120u);
    std::size_t scans = 0, imus = 0, images = 0;
    core::TimeNs last = 0;
    while (auto p = r.next()) {
      const core::TimeNs stamp = sensors::packet_stamp(*p);
      EXPECT_GE(stamp, last);
      last = stamp;
      if (const auto* scan = std::get_if<sensors::LidarScan>(&*p)) {
        EXPECT_EQ(scan->stamp, kT0 + 100'000'000 * static_cast<core::TimeNs>(scans));
        ASSERT_EQ(scan->points.size(), 16u);  // zero points stay: the blind range drops them
        EXPECT_EQ(scan->points[9].offset_ns, 1'000'000u);  // row 1, column 1: t = 1 ms
        EXPECT_EQ(scan->points[9].ring, 1);
        EXPECT_EQ(scan->points[9].x, 3.0f);
        ++scans;
      } else if (const auto* img = std::get_if<sensors::CameraImage>(&*p)) {
        EXPECT_EQ(img->encoding, sensors::ImageEncoding::kPng);
        EXPECT_EQ(img->width, 16u);
        EXPECT_EQ(img->height, 12u);
        ++images;
      } else {
        EXPECT_DOUBLE_EQ(std::get<sensors::ImuSample>(*p).gyro.x(), 0.001 * imus);
        ++imus;
      }
    }
    EXPECT_EQ(scans, 10u);
    EXPECT_EQ(imus, 100u);
    EXPECT_EQ(images, 10u);
  }
}

}  // namespace
}  // namespace rmgs::bag
