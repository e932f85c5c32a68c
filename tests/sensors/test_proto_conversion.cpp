#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "sensors/proto_conversion.hpp"
#include "sensors/stream_order.hpp"

using namespace rmgs;
using sensors::PacketError;

namespace {

sensors::LidarScan sample_scan(std::size_t n) {
  sensors::LidarScan s;
  s.stamp = 1'700'000'000'000'000'000;
  s.frame_id = "livox";
  for (std::size_t i = 0; i < n; ++i) {
    sensors::LidarPoint p;
    p.x = 0.5f * i;
    p.y = -1.25f;
    p.z = 3.0f + i;
    p.intensity = 17.f;
    p.offset_ns = static_cast<std::uint32_t>(i * 4167);
    p.ring = static_cast<std::uint8_t>(i % 6);
    p.tag = 0x10;
    s.points.push_back(p);
  }
  return s;
}

std::string reason_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const PacketError& e) {
    return e.reason();
  }
  return "";
}

}  // namespace

TEST(ProtoConversion, LidarRoundTripAndWireSize) {
  const auto scan = sample_scan(24000);
  const auto wire = sensors::to_proto(scan);
  // A full Avia scan must fit well under gRPC's 4 MiB default.
  EXPECT_LT(wire.ByteSizeLong(), 1u << 20);
  const auto back = sensors::from_proto(wire);
  ASSERT_EQ(back.points.size(), scan.points.size());
  EXPECT_EQ(back.stamp, scan.stamp);
  EXPECT_EQ(back.frame_id, "livox");
  for (std::size_t i = 0; i < scan.points.size(); i += 997) {
    EXPECT_EQ(back.points[i].x, scan.points[i].x);
    EXPECT_EQ(back.points[i].z, scan.points[i].z);
    EXPECT_EQ(back.points[i].offset_ns, scan.points[i].offset_ns);
    EXPECT_EQ(back.points[i].ring, scan.points[i].ring);
    EXPECT_EQ(back.points[i].tag, scan.points[i].tag);
  }
  EXPECT_EQ(back.end_stamp(), scan.stamp + 23999 * 4167);
}

TEST(ProtoConversion, LidarLayoutIsLittleEndianAtDocumentedOffsets) {
  const auto wire = sensors::to_proto(sample_scan(2));
  ASSERT_EQ(wire.point_stride(), 24u);
  const char* rec = wire.points().data() + 24;  // second point
  float z;
  std::uint32_t off;
  std::memcpy(&z, rec + 8, 4);
  std::memcpy(&off, rec + 16, 4);
  EXPECT_EQ(z, 4.0f);
  EXPECT_EQ(off, 4167u);
  EXPECT_EQ(static_cast<unsigned char>(rec[16]), 4167u & 0xFF);  // low byte first
  EXPECT_EQ(rec[20], 1);
}

TEST(ProtoConversion, LidarLongerStrideAccepted) {
  auto wire = sensors::to_proto(sample_scan(3));
  std::string padded;
  for (int i = 0; i < 3; ++i)
    padded += wire.points().substr(24 * i, 24) + std::string(8, '\x7f');
  wire.set_point_stride(32);
  wire.set_points(padded);
  EXPECT_EQ(sensors::from_proto(wire).points[2].z, 5.0f);
}

TEST(ProtoConversion, LidarRejections) {
  const auto good = sensors::to_proto(sample_scan(10));
  auto bad = good;
  bad.set_point_stride(20);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(bad); }), "lidar: bad stride");
  bad = good;
  bad.set_point_count(11);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(bad); }), "lidar: size mismatch");
  bad = good;
  std::string bytes = bad.points();
  const float nan = std::nanf("");
  std::memcpy(bytes.data() + 24 * 3 + 4, &nan, 4);
  bad.set_points(bytes);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(bad); }), "lidar: non-finite point");
  bad = good;
  bad.set_stamp_ns(0);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(bad); }), "lidar: bad stamp");
}

TEST(ProtoConversion, ImuRoundTripAndRejections) {
  std::vector<sensors::ImuSample> s(3);
  for (int i = 0; i < 3; ++i) {
    s[i].stamp = 1000 + i * 5'000'000;
    s[i].gyro = {0.1 * i, 0.2, -0.3};
    s[i].accel = {0.0, 0.01, 1.0};
    s[i].unit = sensors::AccelUnit::kG;
  }
  const auto back = sensors::from_proto(sensors::to_proto(s));
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].stamp, s[2].stamp);
  EXPECT_EQ(back[1].gyro, s[1].gyro);
  EXPECT_EQ(back[0].unit, sensors::AccelUnit::kG);

  auto wire = sensors::to_proto(s);
  wire.mutable_samples(2)->set_stamp_ns(10);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(wire); }), "imu: stamp went backwards");
  wire = sensors::to_proto(s);
  wire.mutable_samples(1)->mutable_linear_acceleration()->set_z(INFINITY);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(wire); }), "imu: non-finite value");
}

TEST(ProtoConversion, ImageRoundTripAndRejections) {
  sensors::CameraImage img;
  img.stamp = 42;
  img.encoding = sensors::ImageEncoding::kRgb8;
  img.width = 4;
  img.height = 2;
  img.data.assign(4 * 2 * 3, 9);
  img.held_out = true;
  const auto back = sensors::from_proto(sensors::to_proto(img));
  EXPECT_EQ(back.data, img.data);
  EXPECT_TRUE(back.held_out);

  auto wire = sensors::to_proto(img);
  wire.set_width(5);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(wire); }), "image: size mismatch");
  wire = sensors::to_proto(img);
  wire.set_encoding(rmgs::v1::IMAGE_ENCODING_JPEG);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(wire); }), "image: bad signature");
  wire.set_data(std::string("\xFF\xD8\xFF\xE0", 4));
  EXPECT_EQ(sensors::from_proto(wire).encoding, sensors::ImageEncoding::kJpeg);
  wire.set_encoding(static_cast<rmgs::v1::ImageEncoding>(99));
  EXPECT_EQ(reason_of([&] { sensors::from_proto(wire); }), "image: unknown encoding");
  wire = sensors::to_proto(img);
  wire.set_height(0);
  EXPECT_EQ(reason_of([&] { sensors::from_proto(wire); }), "image: bad size");
}

TEST(StreamOrderCheck, EachStreamMustNotGoBack) {
  sensors::StreamOrderCheck check;
  sensors::ImuSample imu;
  imu.stamp = 100;
  sensors::LidarScan scan;
  scan.stamp = 50;  // older than the IMU: streams are independent
  EXPECT_NO_THROW(check.check(imu));
  EXPECT_NO_THROW(check.check(scan));
  EXPECT_NO_THROW(check.check(imu)) << "a repeated IMU stamp is tolerated";
  EXPECT_EQ(reason_of([&] { check.check(scan); }), "lidar: duplicate stamp");
  scan.stamp = 40;
  EXPECT_EQ(reason_of([&] { check.check(scan); }), "lidar: stamp went backwards");
  scan.stamp = 60;
  EXPECT_NO_THROW(check.check(scan)) << "a rejected packet must not change the state";
  imu.stamp = 99;
  EXPECT_EQ(reason_of([&] { check.check(imu); }), "imu: stamp went backwards");
}
