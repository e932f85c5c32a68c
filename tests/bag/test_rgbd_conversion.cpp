// rmgs-bag from-rgbd's library part on the real 3DMatch frames (../shared/data/real/
// rgbd_3dmatch): the bag read back with bag::BagReader, the configs through their loaders,
// the TUM poses against the pose files; input validation on broken copies of the frames;
// and the writer's PointCloud2 output that the conversion relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "bag/bag_reader.hpp"
#include "bag/bag_writer.hpp"
#include "bag/rgbd_conversion.hpp"
#include "bag_test_util.hpp"
#include "core/error.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;

const fs::path kRoot = fs::path(RMGS_SHARED_DATA) / "real/rgbd_3dmatch";
const fs::path kSeq = kRoot / "seq-01";
constexpr core::TimeNs kStart = 1700000000000000000;

std::string frame_file(int i, const char* suffix) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "frame-%06d.%s", i, suffix);
  return (kSeq / buf).string();
}

// The dataset as a user would describe it, built in code (not through dataset.yaml).
DatasetConfig rgbd_dataset() {
  DatasetConfig d;
  d.name = "rgbd";
  d.lidar_topic = "/rgbd/points";
  d.lidar_type = kPointCloud2Type;
  d.camera_topic = "/rgbd/image";
  d.camera_type = kImageType;
  return d;
}

struct Packets {
  std::vector<sensors::LidarScan> scans;
  std::vector<sensors::CameraImage> images;
};

Packets read_all(const std::string& bag, const DatasetConfig& d) {
  Packets out;
  BagReader r(bag, d);
  while (auto p = r.next()) {
    if (auto* s = std::get_if<sensors::LidarScan>(&*p))
      out.scans.push_back(std::move(*s));
    else if (auto* im = std::get_if<sensors::CameraImage>(&*p))
      out.images.push_back(std::move(*im));
    else
      ADD_FAILURE() << "unexpected IMU packet";
  }
  return out;
}

core::Mat4 read_matrix4(const std::string& path) {
  std::ifstream in(path);
  core::Mat4 M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      in >> M(r, c);
  EXPECT_TRUE(in) << path;
  return M;
}

fs::path fresh_dir(const std::string& stem) {
  const fs::path d = test::temp_bag(stem);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

class RealRgbd : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kSeq / "frame-000000.color.png"))
      GTEST_SKIP() << "real RGB-D frames absent: " << kRoot;
  }

  // A writable copy of the frames and K, to break one file at a time.
  fs::path copy_frames(const std::string& stem) {
    const fs::path d = fresh_dir(stem);
    for (const auto& e : fs::directory_iterator(kSeq))
      fs::copy_file(e.path(), d / e.path().filename());
    fs::copy_file(kRoot / "camera-intrinsics.txt", d / "camera-intrinsics.txt");
    return d;
  }

  static void replace_file(const fs::path& p, const std::string& text) {
    fs::remove(p);
    std::ofstream(p) << text;
  }

  static std::string conversion_error(const fs::path& dir, const RgbdConversionOptions& o = {}) {
    const fs::path out = dir / "out";
    try {
      convert_rgbd_folder(dir.string(), out.string(), o);
    } catch (const core::InputError& e) {
      EXPECT_FALSE(fs::exists(out / "rgbd.bag")) << "a failed conversion left a bag";
      return e.what();
    }
    ADD_FAILURE() << "conversion of " << dir << " did not fail";
    return "";
  }
};

TEST_F(RealRgbd, BagHoldsEveryValidDepthPixelAndTheImages) {
  const fs::path out = fresh_dir("out");
  RgbdConversionOptions o;
  o.held_out = {1};
  const RgbdConversionResult res = convert_rgbd_folder(kRoot.string(), out.string(), o);
  EXPECT_EQ(res.frames_dir, kSeq.string());
  ASSERT_EQ(res.stamps.size(), 3u);
  EXPECT_EQ(res.width, 640u);
  EXPECT_EQ(res.height, 480u);

  const Packets pk = read_all(res.bag_path, rgbd_dataset());
  ASSERT_EQ(pk.scans.size(), 3u);
  ASSERT_EQ(pk.images.size(), 3u);
  const double fx = 570.342205, fy = 570.342205, cx = 320, cy = 240;  // camera-intrinsics.txt
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    const core::TimeNs stamp = kStart + i * 100'000'000LL;  // 10 Hz default
    EXPECT_EQ(res.stamps[i], stamp);

    const auto& img = pk.images[i];
    EXPECT_EQ(img.stamp, stamp);
    EXPECT_EQ(img.encoding, sensors::ImageEncoding::kRgb8);
    EXPECT_EQ(img.width, 640u);
    EXPECT_EQ(img.height, 480u);
    const cv::Mat bgr = cv::imread(frame_file(i, "color.png"), cv::IMREAD_COLOR);
    ASSERT_EQ(img.data.size(), 640u * 480u * 3u);
    for (int k : {0, 12345, 307199}) {  // pixels: first, some, last
      const auto* want = bgr.ptr<std::uint8_t>(k / 640) + 3 * (k % 640);
      EXPECT_EQ(img.data[3 * k + 0], want[2]) << k;
      EXPECT_EQ(img.data[3 * k + 1], want[1]) << k;
      EXPECT_EQ(img.data[3 * k + 2], want[0]) << k;
    }

    const cv::Mat depth = cv::imread(frame_file(i, "depth.png"), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16UC1);
    const auto& scan = pk.scans[i];
    EXPECT_EQ(scan.stamp, stamp);
    EXPECT_EQ(scan.frame_id, "camera");
    EXPECT_EQ(scan.points.size(), static_cast<std::size_t>(cv::countNonZero(depth)));
    EXPECT_EQ(res.points_per_frame[i], scan.points.size());
    ASSERT_GT(scan.points.size(), 100000u);  // ~266k valid pixels of 307k
    // Every point projects back onto an integer pixel whose depth is the point's z.
    for (std::size_t k = 0; k < scan.points.size(); k += 997) {
      const auto& p = scan.points[k];
      ASSERT_GT(p.z, 0.0f);
      EXPECT_EQ(p.offset_ns, 0u);
      const double u = fx * p.x / p.z + cx, v = fy * p.y / p.z + cy;
      const long ui = std::lround(u), vi = std::lround(v);
      ASSERT_NEAR(u, static_cast<double>(ui), 1e-3) << k;
      ASSERT_NEAR(v, static_cast<double>(vi), 1e-3) << k;
      ASSERT_TRUE(ui >= 0 && ui < 640 && vi >= 0 && vi < 480) << k;
      EXPECT_NEAR(p.z, depth.at<std::uint16_t>(static_cast<int>(vi), static_cast<int>(ui)) / 1000.0,
                  1e-6)
          << k;
    }
  }

  // The dataset.yaml written beside the bag reads back with the held-out stamp.
  const DatasetConfig loaded = load_dataset_config(res.dataset_path);
  EXPECT_EQ(loaded.lidar_topic, "/rgbd/points");
  EXPECT_EQ(loaded.lidar_type, kPointCloud2Type);
  EXPECT_EQ(loaded.camera_topic, "/rgbd/image");
  EXPECT_TRUE(loaded.imu_topic.empty());
  ASSERT_EQ(res.held_out_stamps, std::vector<core::TimeNs>{kStart + 100'000'000});
  EXPECT_EQ(loaded.held_out_stamps, res.held_out_stamps);
  EXPECT_EQ(load_held_out_stamps(res.held_out_path), res.held_out_stamps);
}

TEST_F(RealRgbd, GroundTruthIsThePoseFilesAndSensorsYamlLoads) {
  const fs::path out = fresh_dir("out");
  RgbdConversionOptions o;
  o.rate_hz = 30;
  o.start_ns = 1600000000123456789;
  const RgbdConversionResult res = convert_rgbd_folder(kSeq.string(), out.string(), o);

  std::ifstream in(res.groundtruth_path);
  std::string line;
  int i = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    ASSERT_LT(i, 3);
    std::istringstream ls(line);
    std::string t;
    double x, y, z, qx, qy, qz, qw;
    ASSERT_TRUE(ls >> t >> x >> y >> z >> qx >> qy >> qz >> qw) << line;
    const core::TimeNs stamp = 1600000000123456789 + std::llround(i * 1e9 / 30);
    char want[32];
    std::snprintf(want, sizeof want, "%lld.%09lld", static_cast<long long>(stamp / 1000000000),
                  static_cast<long long>(stamp % 1000000000));
    EXPECT_EQ(t, want);
    EXPECT_EQ(res.stamps[i], stamp);
    const core::Mat4 M = read_matrix4(frame_file(i, "pose.txt"));
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    EXPECT_NEAR(q.norm(), 1.0, 1e-8);
    EXPECT_LT((q.toRotationMatrix() - M.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 1e-5) << line;
    EXPECT_LT((core::Vec3(x, y, z) - M.topRightCorner<3, 1>()).cwiseAbs().maxCoeff(), 1e-9);
    ++i;
  }
  EXPECT_EQ(i, 3);

  const sensors::SensorConfig s = sensors::load_sensor_config(res.sensors_path);
  EXPECT_TRUE(s.has_camera);
  EXPECT_EQ(s.camera.width, 640u);
  EXPECT_EQ(s.camera.height, 480u);
  EXPECT_DOUBLE_EQ(s.camera.fx, 570.342205);
  EXPECT_DOUBLE_EQ(s.camera.fy, 570.342205);
  EXPECT_DOUBLE_EQ(s.camera.cx, 320.0);
  EXPECT_DOUBLE_EQ(s.camera.cy, 240.0);
  for (double d : s.camera.distortion)
    EXPECT_EQ(d, 0.0);
  EXPECT_LT((s.T_imu_lidar.matrix() - core::Mat4::Identity()).norm(), 1e-12);
  EXPECT_LT((s.T_imu_camera.matrix() - core::Mat4::Identity()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(s.lidar_blind_range_m, 0.1);

  // No frames held out: an empty stamps file, no evaluation section.
  EXPECT_TRUE(load_held_out_stamps(res.held_out_path).empty());
  EXPECT_TRUE(load_dataset_config(res.dataset_path).held_out_stamps_path.empty());
}

TEST_F(RealRgbd, StrideAndMaxDepthSubsample) {
  const fs::path out = fresh_dir("out");
  RgbdConversionOptions o;
  o.stride = 3;
  o.max_depth_m = 2.0;
  const RgbdConversionResult res = convert_rgbd_folder(kSeq.string(), out.string(), o);
  const Packets pk = read_all(res.bag_path, rgbd_dataset());
  ASSERT_EQ(pk.scans.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const cv::Mat depth = cv::imread(frame_file(i, "depth.png"), cv::IMREAD_UNCHANGED);
    std::size_t want = 0;
    for (int v = 0; v < depth.rows; v += 3)
      for (int u = 0; u < depth.cols; u += 3) {
        const std::uint16_t d = depth.at<std::uint16_t>(v, u);
        want += d != 0 && d <= 2000;
      }
    EXPECT_EQ(pk.scans[i].points.size(), want) << i;
    EXPECT_GT(want, 1000u);
    for (const auto& p : pk.scans[i].points)
      ASSERT_LE(p.z, 2.0f);
  }
}

TEST_F(RealRgbd, MalformedPoseIsAnErrorNamingTheFile) {
  const fs::path d = copy_frames("frames");
  const fs::path pose = d / "frame-000001.pose.txt";

  replace_file(pose, "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0\n");  // 15 numbers
  std::string e = conversion_error(d);
  EXPECT_NE(e.find(pose.string()), std::string::npos) << e;
  EXPECT_NE(e.find("16 numbers"), std::string::npos) << e;

  replace_file(pose, "1 0 0 0\n0 1 0 0\n0 0 1 zero\n0 0 0 1\n");
  e = conversion_error(d);
  EXPECT_NE(e.find(pose.string()), std::string::npos) << e;
  EXPECT_NE(e.find("'zero' is not a finite number"), std::string::npos) << e;

  replace_file(pose, "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");  // scaled
  e = conversion_error(d);
  EXPECT_NE(e.find(pose.string()), std::string::npos) << e;
  EXPECT_NE(e.find("not a rotation"), std::string::npos) << e;

  replace_file(pose, "1 0 0 0\n0 1 0 0\n0 0 -1 0\n0 0 0 1\n");  // a reflection
  e = conversion_error(d);
  EXPECT_NE(e.find("not a rotation"), std::string::npos) << e;

  replace_file(pose, "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n");
  e = conversion_error(d);
  EXPECT_NE(e.find("last row must be 0 0 0 1"), std::string::npos) << e;

  fs::remove(pose);
  e = conversion_error(d);
  EXPECT_NE(e.find(pose.string() + ": missing"), std::string::npos) << e;
}

TEST_F(RealRgbd, OtherBrokenInputsAreErrorsNamingTheFile) {
  const fs::path d = copy_frames("frames");

  // A depth image of the wrong size.
  const fs::path depth = d / "frame-000002.depth.png";
  fs::remove(depth);
  ASSERT_TRUE(cv::imwrite(depth.string(), cv::Mat(240, 320, CV_16UC1, cv::Scalar(1000))));
  std::string e = conversion_error(d);
  EXPECT_NE(e.find(depth.string() + ": 320x240, but its color image is 640x480"), std::string::npos)
      << e;
  // An 8-bit depth image.
  fs::remove(depth);
  ASSERT_TRUE(cv::imwrite(depth.string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(10))));
  e = conversion_error(d);
  EXPECT_NE(e.find(depth.string() + ": expected a 16-bit single-channel PNG"), std::string::npos)
      << e;
  // Not a PNG at all.
  replace_file(depth, "not a png");
  e = conversion_error(d);
  EXPECT_NE(e.find(depth.string() + ": not a PNG file"), std::string::npos) << e;
  fs::remove(depth);
  e = conversion_error(d);
  EXPECT_NE(e.find(depth.string() + ": missing"), std::string::npos) << e;
  fs::copy_file(kSeq / "frame-000002.depth.png", depth);

  // Intrinsics.
  const fs::path K = d / "camera-intrinsics.txt";
  replace_file(K, "570 0 320\n0 570 240\n");
  e = conversion_error(d);
  EXPECT_NE(e.find(K.string() + ": expected a 3x3 matrix (9 numbers), found 6"), std::string::npos)
      << e;
  replace_file(K, "570 1 320\n0 570 240\n0 0 1\n");
  e = conversion_error(d);
  EXPECT_NE(e.find("skew"), std::string::npos) << e;
  fs::remove(K);
  e = conversion_error(d);
  EXPECT_NE(e.find("camera-intrinsics.txt: missing"), std::string::npos) << e;
  fs::copy_file(kRoot / "camera-intrinsics.txt", K);

  // Options.
  RgbdConversionOptions o;
  o.held_out = {7};
  e = conversion_error(d, o);
  EXPECT_NE(e.find("--held-out 7: no frame-7"), std::string::npos) << e;
  o = {};
  o.stride = 0;
  e = conversion_error(d, o);
  EXPECT_NE(e.find("--stride"), std::string::npos) << e;
  o = {};
  o.rate_hz = 0;
  e = conversion_error(d, o);
  EXPECT_NE(e.find("--rate"), std::string::npos) << e;

  // Empty folder.
  const fs::path empty = fresh_dir("empty");
  e = conversion_error(empty);
  EXPECT_NE(e.find("no frame-NNNNNN.color.png"), std::string::npos) << e;

  // Repaired, the copy converts.
  EXPECT_NO_THROW(convert_rgbd_folder(d.string(), (d / "out").string()));
}

// The writer side the conversion relies on: a LidarScan to a PointCloud2 topic and back.
TEST(PointCloud2Writer, RoundTripsEveryPointField) {
  DatasetConfig d = rgbd_dataset();
  d.camera_topic.clear();
  sensors::LidarScan s;
  s.stamp = kStart;
  s.frame_id = "velodyne";
  for (int i = 0; i < 50; ++i) {
    sensors::LidarPoint p;
    p.x = 0.1f * i;
    p.y = -0.2f * i;
    p.z = 1.0f + 0.01f * i;
    p.intensity = 3.5f * i;
    p.offset_ns = 1000000u * i + 7u;
    p.ring = static_cast<std::uint8_t>(i % 16);
    p.tag = static_cast<std::uint8_t>(i % 3);
    s.points.push_back(p);
  }
  const fs::path bag = test::temp_bag("pc2.bag");
  {
    BagWriter w(bag.string(), d);
    w.write(s);
    sensors::LidarScan empty;
    empty.stamp = kStart + 1000;
    w.write(empty);
  }
  const Packets pk = read_all(bag.string(), d);
  ASSERT_EQ(pk.scans.size(), 2u);
  const auto& r = pk.scans[0];
  EXPECT_EQ(r.stamp, s.stamp);
  EXPECT_EQ(r.frame_id, "velodyne");
  ASSERT_EQ(r.points.size(), s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    EXPECT_EQ(r.points[i].x, s.points[i].x);
    EXPECT_EQ(r.points[i].y, s.points[i].y);
    EXPECT_EQ(r.points[i].z, s.points[i].z);
    EXPECT_EQ(r.points[i].intensity, s.points[i].intensity);
    EXPECT_EQ(r.points[i].offset_ns, s.points[i].offset_ns);
    EXPECT_EQ(r.points[i].ring, s.points[i].ring);
    EXPECT_EQ(r.points[i].tag, s.points[i].tag);
  }
  EXPECT_TRUE(pk.scans[1].points.empty());
  EXPECT_EQ(pk.scans[1].stamp, kStart + 1000);
}

TEST(PointCloud2Writer, AutoTypeStillWritesCustomMsgAndTypesAreChecked) {
  DatasetConfig d = rgbd_dataset();
  d.camera_topic.clear();
  d.lidar_type = "auto";
  sensors::LidarScan s;
  s.stamp = kStart;
  s.points.resize(3);
  const fs::path bag = test::temp_bag("auto.bag");
  {
    BagWriter w(bag.string(), d);
    w.write(s);
  }
  DatasetConfig want_custom = d;
  want_custom.lidar_type = kCustomMsgType;
  EXPECT_EQ(read_all(bag.string(), want_custom).scans.size(), 1u);
  DatasetConfig want_pc2 = d;
  want_pc2.lidar_type = kPointCloud2Type;
  EXPECT_THROW(BagReader(bag.string(), want_pc2), core::InputError);
}

}  // namespace
}  // namespace rmgs::bag
