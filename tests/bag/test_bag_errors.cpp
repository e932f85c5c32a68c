// Bad bags and bad writes fail with core::InputError messages that say what is wrong.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "bag/bag_reader.hpp"
#include "bag/bag_writer.hpp"
#include "bag_test_util.hpp"
#include "core/error.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr core::TimeNs kT0 = 1700000000'000000000;

// A small valid bag with all three sensors; returns its path.
fs::path write_good_bag(BagCompression compression = BagCompression::kNone) {
  const auto path = test::temp_bag("good.bag");
  BagWriter w(path.string(), test::livo2_dataset(), compression);
  for (int i = 0; i < 20; ++i) {
    sensors::ImuSample s;
    s.stamp = kT0 + i * 5'000'000;
    s.accel = {0, 0, 1};
    w.write(s);
  }
  sensors::LidarScan scan;
  scan.stamp = kT0 + 1;
  scan.points.resize(100);
  w.write(scan);
  sensors::CameraImage img;  // a JPEG header of a 16x16 image
  img.stamp = kT0 + 2;
  img.data = {0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x11, 0x08, 0x00, 0x10, 0x00, 0x10, 0x03,
              0x01, 0x22, 0x00, 0x02, 0x11, 0x01, 0x03, 0x11, 0x01, 0xFF, 0xD9};
  w.write(img);
  return path;
}

std::string read_error(const fs::path& path, const DatasetConfig& d) {
  try {
    BagReader r(path.string(), d);
    while (r.next()) {
    }
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<char> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void dump(const fs::path& p, const std::vector<char>& bytes, std::size_t n) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(n));
}

TEST(Errors, TheGoodBagReadsWithoutError) {
  EXPECT_EQ(read_error(write_good_bag(), test::livo2_dataset()), "");
}

TEST(Errors, MissingFile) {
  const auto e = read_error("/nonexistent/dir/x.bag", test::livo2_dataset());
  EXPECT_THAT(e, HasSubstr("/nonexistent/dir/x.bag"));
  EXPECT_THAT(e, HasSubstr("file not found"));
}

TEST(Errors, NotABag) {
  const auto path = test::temp_bag("text.bag");
  std::ofstream(path) << "hello, not a bag\n";
  EXPECT_THAT(read_error(path, test::livo2_dataset()), HasSubstr("cannot be read as a ROS1 bag"));
}

TEST(Errors, TruncatedFile) {
  for (auto compression : {BagCompression::kNone, BagCompression::kBz2}) {
    const auto bytes = slurp(write_good_bag(compression));
    ASSERT_GT(bytes.size(), 1000u);
    // Cut inside the chunk data, inside the index at the end, and a few bytes short.
    for (std::size_t n : {bytes.size() / 2, bytes.size() - 100, bytes.size() - 3}) {
      const auto cut = test::temp_bag("cut.bag");
      dump(cut, bytes, n);
      const auto e = read_error(cut, test::livo2_dataset());
      EXPECT_THAT(e, HasSubstr(cut.string())) << n;
      EXPECT_THAT(e, HasSubstr("truncated or corrupt")) << n;
    }
  }
}

TEST(Errors, CorruptCompressedChunkFailsPerMessage) {
  // The index (at the end) is intact, so the bag opens; the damaged chunk fails on read.
  for (auto compression : {BagCompression::kBz2, BagCompression::kLz4}) {
    auto bytes = slurp(write_good_bag(compression));
    for (std::size_t i = bytes.size() / 3; i < bytes.size() / 3 + 64; ++i)
      bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
    const auto path = test::temp_bag("corrupt.bag");
    dump(path, bytes, bytes.size());
    BagReader r(path.string(), test::livo2_dataset());
    try {
      r.next();
      FAIL() << "expected an InputError";
    } catch (const core::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("cannot be decoded"));
      EXPECT_THAT(e.what(), HasSubstr("message 0 on /livox/imu"));
    }
  }
}

TEST(Errors, MissingTopicListsTheTopicsPresent) {
  DatasetConfig d = test::livo2_dataset();
  d.camera_topic = "/camera/nope";
  const auto e = read_error(write_good_bag(), d);
  EXPECT_THAT(e, HasSubstr("camera topic '/camera/nope'"));
  EXPECT_THAT(e, HasSubstr("is not in the bag"));
  EXPECT_THAT(e, HasSubstr("/livox/imu"));
}

TEST(Errors, UnsupportedTypeOnATopic) {
  DatasetConfig d = test::livo2_dataset();
  d.imu_topic = "/livox/lidar";  // a CustomMsg topic as IMU
  d.lidar_topic = "";
  const auto e = read_error(write_good_bag(), d);
  EXPECT_THAT(e, HasSubstr("imu topic '/livox/lidar' has type livox_ros_driver/CustomMsg"));
  EXPECT_THAT(e, HasSubstr("not supported"));
}

TEST(Errors, TypeDiffersFromTheConfiguredOne) {
  DatasetConfig d = test::livo2_dataset();
  d.lidar_type = kPointCloud2Type;
  EXPECT_THAT(read_error(write_good_bag(), d),
              HasSubstr("has type livox_ros_driver/CustomMsg but the dataset config says "
                        "sensor_msgs/PointCloud2"));
}

TEST(Errors, Md5Mismatch) {
  // Same-length replacement of the Imu MD5 in every connection record keeps the bag valid.
  auto bytes = slurp(write_good_bag());
  const std::string md5 = "6a62c6daae103f4ff57a132d6f95cec2";
  std::string text(bytes.begin(), bytes.end());
  std::size_t hits = 0;
  for (auto pos = text.find(md5); pos != std::string::npos; pos = text.find(md5, pos + 1)) {
    std::copy_n("00000000000000000000000000000000", 32, bytes.begin() + pos);
    ++hits;
  }
  ASSERT_GE(hits, 1u);
  const auto path = test::temp_bag("md5.bag");
  dump(path, bytes, bytes.size());
  const auto e = read_error(path, test::livo2_dataset());
  EXPECT_THAT(e, HasSubstr("has MD5 00000000000000000000000000000000, expected " + md5));
}

TEST(Errors, UndecodableMessageNamesTopicAndIndexAndReadingGoesOn) {
  const auto path = test::temp_bag("badjpeg.bag");
  DatasetConfig d = test::livo2_dataset();
  d.lidar_topic = "";
  {
    BagWriter w(path.string(), d);
    sensors::CameraImage img;
    img.encoding = sensors::ImageEncoding::kJpeg;
    img.data = {1, 2, 3, 4, 5};  // not a JPEG stream
    for (int i = 0; i < 2; ++i) {
      img.stamp = kT0 + i;
      w.write(img);
    }
    sensors::ImuSample s;
    s.stamp = kT0 + 10;
    w.write(s);
  }
  BagReader r(path.string(), d);
  try {
    r.next();
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("message 0 on /left_camera/image/compressed"));
    EXPECT_THAT(e.what(), HasSubstr("not a valid jpeg stream"));
  }
  EXPECT_THROW(r.next(), core::InputError);  // message 1, same fault
  auto p = r.next();
  ASSERT_TRUE(p.has_value());
  EXPECT_TRUE(std::holds_alternative<sensors::ImuSample>(*p));
  EXPECT_FALSE(r.next().has_value());
}

TEST(WriterErrors, UnwritablePath) {
  try {
    BagWriter w("/nonexistent/dir/out.bag", test::livo2_dataset());
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/out.bag: cannot be written"));
  }
}

TEST(WriterErrors, BadPackets) {
  DatasetConfig d = test::livo2_dataset();
  d.camera_topic = "";
  BagWriter w(test::temp_bag("w.bag").string(), d);
  sensors::ImuSample s;  // stamp 0
  EXPECT_THROW(w.write(s), core::InputError);
  sensors::CameraImage img;
  img.stamp = kT0;
  try {
    w.write(img);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("has no camera topic"));
  }
}

TEST(WriterErrors, RawImageSizeAndTypeConflicts) {
  DatasetConfig d = test::livo2_dataset();
  d.camera_type = kCompressedImageType;
  BagWriter w(test::temp_bag("w.bag").string(), d);
  sensors::CameraImage raw;
  raw.stamp = kT0;
  raw.encoding = sensors::ImageEncoding::kRgb8;
  raw.width = 2;
  raw.height = 2;
  raw.data.resize(12);
  EXPECT_THROW(w.write(raw), core::InputError);  // the config wants CompressedImage
  d.camera_type = "auto";
  BagWriter w2(test::temp_bag("w2.bag").string(), d);
  raw.data.resize(11);
  EXPECT_THROW(w2.write(raw), core::InputError);  // 11 bytes for 2x2 rgb8
  raw.data.resize(12);
  w2.write(raw);
  sensors::CameraImage jpeg;
  jpeg.stamp = kT0 + 1;
  EXPECT_THROW(w2.write(jpeg), core::InputError);  // Image topic cannot take CompressedImage
}

}  // namespace
}  // namespace rmgs::bag
