// Write -> read round trips of every packet type through a real ROS1 bag file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <variant>

#include "bag/bag_reader.hpp"
#include "bag/bag_writer.hpp"
#include "bag/dataset_config.hpp"
#include "bag_test_util.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;
using sensors::AccelUnit;
using sensors::CameraImage;
using sensors::ImageEncoding;
using sensors::ImuSample;
using sensors::LidarScan;

constexpr core::TimeNs kT0 = 1700000000'000000000;

using test::fake_jpeg;

std::vector<std::uint8_t> fake_png(std::uint32_t w, std::uint32_t h) {
  std::vector<std::uint8_t> d = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n',
                                 0,    0,   0,   13,  'I',  'H',  'D',  'R'};
  for (std::uint32_t v : {w, h})
    for (int s = 24; s >= 0; s -= 8)
      d.push_back(std::uint8_t(v >> s));
  d.insert(d.end(), {8, 2, 0, 0, 0, 0xDE, 0xAD, 0xBE, 0xEF});
  return d;
}

LidarScan make_scan(core::TimeNs stamp, int n) {
  LidarScan s;
  s.stamp = stamp;
  s.frame_id = "livox_frame";
  for (int i = 0; i < n; ++i) {
    sensors::LidarPoint p;
    p.x = 0.5f * i;
    p.y = -0.25f * i;
    p.z = 1.0f + 0.01f * i;
    p.intensity = static_cast<float>(i % 256);
    p.offset_ns = static_cast<std::uint32_t>(i) * 4000u;
    p.ring = static_cast<std::uint8_t>(i % 6);
    p.tag = static_cast<std::uint8_t>(i % 3 == 0 ? 0x10 : 0);
    s.points.push_back(p);
  }
  return s;
}

ImuSample make_imu(core::TimeNs stamp, int i) {
  ImuSample s;
  s.stamp = stamp;
  s.gyro = {0.01 * i, -0.02, 0.03};
  s.accel = {0.001 * i, 0.02, 1.0};
  s.unit = AccelUnit::kG;
  return s;
}

std::vector<sensors::SensorPacket> read_all(const fs::path& path, const DatasetConfig& d) {
  BagReader r(path.string(), d);
  std::vector<sensors::SensorPacket> out;
  while (auto p = r.next())
    out.push_back(std::move(*p));
  EXPECT_EQ(out.size(), r.message_count());
  return out;
}

void expect_equal(const sensors::SensorPacket& got, const sensors::SensorPacket& want) {
  ASSERT_EQ(got.index(), want.index());
  if (const auto* w = std::get_if<ImuSample>(&want)) {
    const auto& g = std::get<ImuSample>(got);
    EXPECT_EQ(g.stamp, w->stamp);
    EXPECT_EQ(g.gyro, w->gyro);
    EXPECT_EQ(g.accel, w->accel);
    EXPECT_EQ(g.unit, w->unit);
  } else if (const auto* w = std::get_if<LidarScan>(&want)) {
    const auto& g = std::get<LidarScan>(got);
    EXPECT_EQ(g.stamp, w->stamp);
    EXPECT_EQ(g.frame_id, w->frame_id);
    ASSERT_EQ(g.points.size(), w->points.size());
    for (std::size_t i = 0; i < g.points.size(); ++i) {
      const auto &a = g.points[i], &b = w->points[i];
      ASSERT_EQ(a.x, b.x) << i;
      ASSERT_EQ(a.y, b.y) << i;
      ASSERT_EQ(a.z, b.z) << i;
      ASSERT_EQ(a.intensity, b.intensity) << i;
      ASSERT_EQ(a.offset_ns, b.offset_ns) << i;
      ASSERT_EQ(a.ring, b.ring) << i;
      ASSERT_EQ(a.tag, b.tag) << i;
    }
  } else {
    const auto& g = std::get<CameraImage>(got);
    const auto& w2 = std::get<CameraImage>(want);
    EXPECT_EQ(g.stamp, w2.stamp);
    EXPECT_EQ(g.encoding, w2.encoding);
    EXPECT_EQ(g.width, w2.width);
    EXPECT_EQ(g.height, w2.height);
    EXPECT_EQ(g.data, w2.data);
  }
}

}  // namespace

// Readable parameter names in test output.
void PrintTo(BagCompression c, std::ostream* os) {
  *os << (c == BagCompression::kNone ? "none" : c == BagCompression::kLz4 ? "lz4" : "bz2");
}

namespace {

class RoundTrip : public ::testing::TestWithParam<BagCompression> {};

TEST_P(RoundTrip, AllTypesComeBackEqualAndInTimeOrder) {
  const auto path = test::temp_bag("all.bag");
  const DatasetConfig d = test::livo2_dataset();
  std::vector<sensors::SensorPacket> want;
  for (int i = 0; i < 60; ++i)  // 0.3 s of IMU at 200 Hz
    want.emplace_back(make_imu(kT0 + i * 5'000'000, i));
  for (int k = 0; k < 3; ++k) {
    want.emplace_back(make_scan(kT0 + 1'000'000 + k * 100'000'000, 500 + k));
    CameraImage img;
    img.stamp = kT0 + 2'000'000 + k * 100'000'000;
    img.encoding = k == 1 ? ImageEncoding::kPng : ImageEncoding::kJpeg;
    img.width = 640;
    img.height = 512;
    img.data = k == 1 ? fake_png(640, 512) : fake_jpeg(640, 512, std::uint8_t(k));
    want.emplace_back(img);
  }
  {
    // Written per sensor, not interleaved: the reader must merge them by time.
    BagWriter w(path.string(), d, GetParam());
    for (const auto& p : want)
      w.write(p);
  }
  std::stable_sort(want.begin(), want.end(), [](const auto& a, const auto& b) {
    return sensors::packet_stamp(a) < sensors::packet_stamp(b);
  });
  BagReader r(path.string(), d);
  EXPECT_EQ(r.message_count(), want.size());
  EXPECT_EQ(r.start_stamp(), kT0);
  EXPECT_EQ(r.end_stamp(), kT0 + 295'000'000);
  const auto got = read_all(path, d);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE("packet " + std::to_string(i));
    expect_equal(got[i], want[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Compression, RoundTrip,
                         ::testing::Values(BagCompression::kNone, BagCompression::kLz4,
                                           BagCompression::kBz2),
                         [](const auto& info) {
                           switch (info.param) {
                             case BagCompression::kNone:
                               return "none";
                             case BagCompression::kLz4:
                               return "lz4";
                             default:
                               return "bz2";
                           }
                         });

TEST(RoundTripRaw, RawImagesAsSensorMsgsImage) {
  const auto path = test::temp_bag("raw.bag");
  DatasetConfig d;
  d.camera_topic = "/camera/image_raw";
  std::vector<sensors::SensorPacket> want;
  const ImageEncoding encodings[] = {ImageEncoding::kRgb8, ImageEncoding::kBgr8,
                                     ImageEncoding::kMono8};
  for (int k = 0; k < 3; ++k) {
    CameraImage img;
    img.stamp = kT0 + k * 50'000'000;
    img.encoding = encodings[k];
    img.width = 5;
    img.height = 3;
    img.data.resize(5 * 3 * (k == 2 ? 1 : 3));
    for (std::size_t i = 0; i < img.data.size(); ++i)
      img.data[i] = std::uint8_t(i * 7 + k);
    want.emplace_back(img);
  }
  {
    BagWriter w(path.string(), d, BagCompression::kNone);
    for (const auto& p : want)
      w.write(p);
    w.close();
    w.close();  // idempotent
  }
  const auto got = read_all(path, d);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    expect_equal(got[i], want[i]);
}

TEST(RoundTripUnits, MetersPerSecondSamplesAreWrittenInTheDatasetUnit) {
  const auto path = test::temp_bag("units.bag");
  DatasetConfig d = test::livo2_dataset();  // accel in g
  d.lidar_topic = d.camera_topic = "";      // only IMU in this bag
  ImuSample s = make_imu(kT0, 0);
  s.accel = {0, 0, sensors::kStandardGravity};
  s.unit = AccelUnit::kMetersPerSecond2;
  {
    BagWriter w(path.string(), d);
    w.write(s);
  }
  const auto got = read_all(path, d);
  ASSERT_EQ(got.size(), 1u);
  const auto& g = std::get<ImuSample>(got[0]);
  EXPECT_EQ(g.unit, AccelUnit::kG);
  EXPECT_NEAR(g.accel.z(), 1.0, 1e-12);
}

TEST(RoundTripSpeed, TenHertzScansOf24kPointsWriteFasterThanRealTime) {
  const auto path = test::temp_bag("speed.bag");
  DatasetConfig d = test::livo2_dataset();
  d.imu_topic = d.camera_topic = "";
  const LidarScan scan = make_scan(kT0, 24000);
  const auto t0 = std::chrono::steady_clock::now();
  {
    BagWriter w(path.string(), d, BagCompression::kLz4);
    LidarScan s = scan;
    for (int k = 0; k < 20; ++k) {  // 2 s of data
      s.stamp = kT0 + k * 100'000'000;
      w.write(s);
    }
  }
  const double write_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("wrote 20 scans x 24000 points (lz4) in %.3f s\n", write_s);
  // Real time would be 2 s; a shared CI machine gets a wide margin, a regression to per-point
  // allocations or per-message flushes would still show.
  EXPECT_LT(write_s, 2.0);
  BagReader r(path.string(), d);
  std::size_t n = 0;
  while (auto p = r.next()) {
    ASSERT_EQ(std::get<LidarScan>(*p).points.size(), 24000u);
    ++n;
  }
  EXPECT_EQ(n, 20u);
}

}  // namespace
}  // namespace rmgs::bag

namespace rmgs::bag {
namespace {

// A scan recorded at its end (as a real recorder writes it) comes out by its start stamp,
// before the IMU samples recorded while it was being measured.
TEST(BagRoundTrip, ScanRecordedAtItsEndIsReadInStampOrder) {
  const auto path = test::temp_bag("late.bag");
  {
    BagWriter w(path.string(), test::livo2_dataset());
    ImuSample imu;
    imu.unit = AccelUnit::kG;
    imu.accel = {0, 0, 1};
    for (int i = 0; i < 5; ++i) {
      imu.stamp = kT0 + i * 25'000'000;  // 0, 25, 50, 75, 100 ms
      if (i == 4) w.write(make_scan(kT0 + 10'000'000, 8), kT0 + 110'000'000);
      w.write(imu);
    }
  }
  DatasetConfig no_camera = test::livo2_dataset();
  no_camera.camera_topic.clear();
  BagReader r(path.string(), no_camera);
  std::vector<core::TimeNs> stamps;
  std::vector<bool> is_scan;
  while (auto p = r.next()) {
    stamps.push_back(sensors::packet_stamp(*p));
    is_scan.push_back(std::holds_alternative<LidarScan>(*p));
  }
  ASSERT_EQ(stamps.size(), 6u);
  EXPECT_TRUE(std::is_sorted(stamps.begin(), stamps.end()));
  EXPECT_TRUE(is_scan[1]) << "the scan (10 ms) belongs between the IMU at 0 and at 25 ms";
  EXPECT_EQ(r.end_stamp(), kT0 + 110'000'000) << "the index holds the record time";
}

}  // namespace
}  // namespace rmgs::bag
