// PointCloud2 decoding rules (bag/pointcloud2_decoding.hpp) on hand-built clouds.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "bag/compressed_image_size.hpp"
#include "bag/pointcloud2_decoding.hpp"
#include "core/error.hpp"

namespace rmgs::bag {
namespace {

using ::testing::HasSubstr;
constexpr core::TimeNs kHeader = 1700000000'000000000;

// A cloud of xyz float32 + one time field of type T at offset 12.
template <class T>
struct Cloud {
  std::vector<std::uint8_t> bytes;
  PointCloud2View view;
  Cloud(const std::string& time_name, std::uint8_t type, const std::vector<T>& times) {
    const std::uint32_t step = 12 + sizeof(T);
    bytes.resize(step * times.size());
    for (std::size_t i = 0; i < times.size(); ++i) {
      const float xyz[3] = {float(i), 2.0f * i, -1.0f};
      std::memcpy(&bytes[i * step], xyz, 12);
      std::memcpy(&bytes[i * step + 12], &times[i], sizeof(T));
    }
    view.header_stamp = kHeader;
    view.height = 1;
    view.width = static_cast<std::uint32_t>(times.size());
    view.point_step = step;
    view.row_step = step * view.width;
    view.fields = {{"x", 0, kFloat32, 1}, {"y", 4, kFloat32, 1}, {"z", 8, kFloat32, 1}};
    if (!time_name.empty()) view.fields.push_back({time_name, 12, type, 1});
    view.data = bytes.data();
    view.data_size = bytes.size();
  }
};

std::vector<std::uint32_t> offsets(const sensors::LidarScan& s) {
  std::vector<std::uint32_t> o;
  for (const auto& p : s.points)
    o.push_back(p.offset_ns);
  return o;
}

TEST(PointCloud2, OusterUint32NanosecondsRelative) {
  Cloud<std::uint32_t> c("t", kUint32, {0, 1000, 99'000'000});
  const auto s = decode_pointcloud2(c.view);
  EXPECT_EQ(s.stamp, kHeader);
  EXPECT_EQ(offsets(s), (std::vector<std::uint32_t>{0, 1000, 99'000'000}));
  EXPECT_EQ(s.points[2].x, 2.0f);
  EXPECT_EQ(s.points[2].y, 4.0f);
}

TEST(PointCloud2, VelodyneFloatSecondsRelativeBeforeTheHeaderStamp) {
  // Drivers that stamp at the end of the sweep give negative relative times.
  Cloud<float> c("time", kFloat32, {-0.1f, -0.05f, 0.0f});
  const auto s = decode_pointcloud2(c.view);
  EXPECT_NEAR(static_cast<double>(s.stamp - (kHeader - 100'000'000)), 0.0, 10.0);
  EXPECT_EQ(s.points[0].offset_ns, 0u);
  EXPECT_NEAR(s.points[1].offset_ns, 50e6, 10);
  EXPECT_NEAR(s.points[2].offset_ns, 100e6, 10);
}

TEST(PointCloud2, HesaiFloat64AbsoluteSeconds) {
  const double t0 = 1700000000.25;
  Cloud<double> c("timestamp", kFloat64, {t0 + 0.001, t0, t0 + 0.002});
  c.view.header_stamp = 1;  // a header from another clock is ignored for absolute times
  const auto s = decode_pointcloud2(c.view);
  EXPECT_NEAR(static_cast<double>(s.stamp - 1700000000'250000000), 0.0, 1000.0);
  EXPECT_NEAR(s.points[0].offset_ns, 1e6, 1000);
  EXPECT_EQ(s.points[1].offset_ns, 0u);
  EXPECT_NEAR(s.points[2].offset_ns, 2e6, 1000);
}

TEST(PointCloud2, LivoxDriver2Float64AbsoluteNanoseconds) {
  const double t0 = 1.7e18;
  Cloud<double> c("timestamp", kFloat64, {t0, t0 + 5000.0});
  const auto s = decode_pointcloud2(c.view);
  EXPECT_EQ(s.stamp, static_cast<core::TimeNs>(t0));
  // float64 resolves 256 ns at 1.7e18: that is the precision such drivers deliver.
  EXPECT_EQ(s.points[0].offset_ns, 0u);
  EXPECT_NEAR(s.points[1].offset_ns, 5000.0, 256.0);
}

TEST(PointCloud2, LivoxOffsetTimeUint32Nanoseconds) {
  Cloud<std::uint32_t> o("offset_time", kUint32, {7, 3});
  const auto s = decode_pointcloud2(o.view);
  EXPECT_EQ(s.stamp, kHeader);
  EXPECT_EQ(offsets(s), (std::vector<std::uint32_t>{7, 3}));
}

TEST(PointCloud2, ConfiguredFieldAndUnit) {
  Cloud<float> c("my_time", kFloat32, {0.0f, 2.5f});
  EXPECT_EQ(offsets(decode_pointcloud2(c.view)),
            (std::vector<std::uint32_t>{0, 0}));  // not auto-found
  EXPECT_EQ(offsets(decode_pointcloud2(c.view, "my_time", "ms")),
            (std::vector<std::uint32_t>{0, 2'500'000}));
  EXPECT_EQ(offsets(decode_pointcloud2(c.view, "my_time", "us")),
            (std::vector<std::uint32_t>{0, 2500}));
  EXPECT_THAT([&] { decode_pointcloud2(c.view, "nope"); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("'nope' is not in the cloud")));
}

TEST(PointCloud2, NoTimeFieldGivesTheHeaderStamp) {
  Cloud<float> c("", kFloat32, {0.f, 0.f});
  const auto s = decode_pointcloud2(c.view);
  EXPECT_EQ(s.stamp, kHeader);
  EXPECT_EQ(s.points.size(), 2u);
}

TEST(PointCloud2, NonFinitePointsAreDropped) {
  Cloud<std::uint32_t> c("t", kUint32, {1, 2, 3});
  const float nan = std::nanf("");
  std::memcpy(&c.bytes[16], &nan, 4);  // x of point 1
  const auto s = decode_pointcloud2(c.view);
  EXPECT_EQ(s.stamp, kHeader);  // relative times keep the header as the start
  EXPECT_EQ(offsets(s), (std::vector<std::uint32_t>{1, 3}));
}

TEST(PointCloud2, LayoutErrors) {
  auto throws = [](PointCloud2View v, const std::string& what) {
    EXPECT_THAT([&] { decode_pointcloud2(v); },
                ::testing::ThrowsMessage<core::InputError>(HasSubstr(what)));
  };
  Cloud<std::uint32_t> c("t", kUint32, {1, 2});
  auto v = c.view;
  v.data_size -= 1;
  throws(v, "data holds");
  v = c.view;
  v.row_step = 4;
  throws(v, "row_step");
  v = c.view;
  v.fields.erase(v.fields.begin() + 1);
  throws(v, "fields x, y and z are required");
  v = c.view;
  v.fields[3].offset = 14;
  throws(v, "lies outside point_step");
  v = c.view;
  v.fields[3].datatype = 9;
  throws(v, "unknown datatype");
  v = c.view;
  v.is_bigendian = true;
  throws(v, "big-endian");
  Cloud<float> wide("time", kFloat32, {0.0f, 5.0f});  // 5 s in one scan
  throws(wide.view, "span");
}

TEST(CompressedImageSize, JpegAndPngHeaders) {
  std::uint32_t w = 0, h = 0;
  // SOI, a 1-byte DQT, a progressive SOF2 of 1280x1024 with 3 components.
  const std::vector<std::uint8_t> jpeg = {0xFF, 0xD8, 0xFF, 0xDB, 0x00, 0x03, 0x00, 0xFF, 0xC2,
                                          0x00, 0x11, 0x08, 0x04, 0x00, 0x05, 0x00, 0x03, 1,
                                          0x22, 0,    2,    0x11, 1,    3,    0x11, 1};
  EXPECT_TRUE(jpeg_size(jpeg.data(), jpeg.size(), w, h));
  EXPECT_EQ(w, 1280u);
  EXPECT_EQ(h, 1024u);
  EXPECT_FALSE(jpeg_size(jpeg.data(), 10, w, h));
  const std::vector<std::uint8_t> sos = {0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x02};
  EXPECT_FALSE(jpeg_size(sos.data(), sos.size(), w, h));
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13,
                                   'I',  'H', 'D', 'R', 0,    0,    2,    0,    0, 0, 1, 0};
  EXPECT_TRUE(png_size(png.data(), png.size(), w, h));
  EXPECT_EQ(w, 512u);
  EXPECT_EQ(h, 256u);
  png[1] = 'X';
  EXPECT_FALSE(png_size(png.data(), png.size(), w, h));
}

}  // namespace
}  // namespace rmgs::bag
