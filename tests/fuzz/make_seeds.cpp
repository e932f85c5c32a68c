// Writes the seed corpus of the sensor-packet fuzz target (tests/fuzz/corpus/sensor_packets/):
// valid packets of each kind and of each config path, plus malformed ones near each check in
// proto_conversion.cpp. Not part of the build: run by hand after changing the wire format,
//   cmake --build build --target rmgs_fuzz_make_seeds && build/tests/rmgs_fuzz_make_seeds
//   tests/fuzz/corpus/sensor_packets
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "rmgs/v1/slam.pb.h"
#include "sensors/proto_conversion.hpp"

namespace {

using namespace rmgs;
namespace fs = std::filesystem;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;  // a plausible epoch stamp, ns
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

fs::path g_dir;
int g_count = 0;

void write(const std::string& name, const std::string& bytes) {
  std::ofstream(g_dir / name, std::ios::binary) << bytes;
  ++g_count;
}

void write(const std::string& name, const google::protobuf::Message& m) {
  write(name, m.SerializeAsString());
}

v1::ImuBatch imu_batch(int n, std::int64_t t0) {
  v1::ImuBatch b;
  b.set_accel_unit(v1::ACCEL_UNIT_MPS2);
  for (int i = 0; i < n; ++i) {
    auto* s = b.add_samples();
    s->set_stamp_ns(t0 + i * 5'000'000);  // 200 Hz
    s->mutable_angular_velocity()->set_z(0.01 * i);
    s->mutable_linear_acceleration()->set_z(9.81);
  }
  return b;
}

v1::LidarScan lidar_scan(int n, std::int64_t t0) {
  sensors::LidarScan s;
  s.stamp = t0;
  s.frame_id = "livox";
  for (int i = 0; i < n; ++i) {
    sensors::LidarPoint p;
    p.x = 1.0f + i;
    p.y = 0.5f * i;
    p.z = -0.25f;
    p.intensity = 10.0f * i;
    p.offset_ns = static_cast<std::uint32_t>(i) * 100'000;
    p.ring = static_cast<std::uint8_t>(i % 6);
    s.points.push_back(p);
  }
  return sensors::to_proto(s);
}

v1::CameraImage raw_image(v1::ImageEncoding e, std::uint32_t w, std::uint32_t h, std::size_t ch,
                          std::int64_t t) {
  v1::CameraImage m;
  m.set_stamp_ns(t);
  m.set_encoding(e);
  m.set_width(w);
  m.set_height(h);
  std::string d(w * h * ch, '\0');
  for (std::size_t i = 0; i < d.size(); ++i)
    d[i] = static_cast<char>(i * 37);
  m.set_data(d);
  return m;
}

v1::CameraImage compressed_image(v1::ImageEncoding e, const std::string& bytes, std::int64_t t) {
  v1::CameraImage m;
  m.set_stamp_ns(t);
  m.set_encoding(e);
  m.set_width(640);
  m.set_height(480);
  m.set_data(bytes);
  return m;
}

// The first bytes of a baseline JPEG (SOI, APP0/JFIF, start of a DQT) and of a PNG (signature,
// IHDR for 640x480 RGB): the decoder checks signatures only.
const std::string kJpegHead(
    "\xFF\xD8\xFF\xE0\x00\x10JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
    "\xFF\xDB\x00\x43\x00",
    25);
const std::string kPngHead(
    "\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x00\x02\x80\x00\x00\x01\xe0"
    "\x08\x02\x00\x00\x00",
    29);

v1::StreamSensorsRequest stream_of(std::initializer_list<v1::SensorPacket> packets) {
  v1::StreamSensorsRequest r;
  r.set_session_id("s-0001");
  for (const auto& p : packets)
    *r.add_packets() = p;
  return r;
}

v1::SensorPacket imu_packet(const v1::ImuBatch& b) {
  v1::SensorPacket p;
  *p.mutable_imu() = b;
  return p;
}
v1::SensorPacket lidar_packet(const v1::LidarScan& s) {
  v1::SensorPacket p;
  *p.mutable_lidar() = s;
  return p;
}
v1::SensorPacket image_packet(const v1::CameraImage& m) {
  v1::SensorPacket p;
  *p.mutable_image() = m;
  return p;
}

v1::SensorConfig rig(bool camera) {
  sensors::SensorConfig c;
  c.name = "avia";
  c.has_camera = camera;
  c.camera = {640, 480, 400.0, 400.0, 320.0, 240.0, {-0.1, 0.01, 0.0, 0.0, 0.0}};
  c.T_imu_lidar = core::SE3(core::SO3::from_wxyz(1, 0, 0, 0), {0.04, 0.02, -0.03});
  c.T_imu_camera = core::SE3(core::SO3::from_wxyz(0.5, -0.5, 0.5, -0.5), {0.05, 0.0, 0.01});
  c.imu_noise = {1e-3, 1e-2, 1e-5, 1e-4, 200.0};
  c.accel_unit = sensors::AccelUnit::kG;
  c.lidar_time_offset_ns = 1000;
  c.camera_time_offset_ns = -2000;
  return sensors::to_proto(c);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  g_dir = argv[1];
  fs::create_directories(g_dir);

  // Valid packets, one kind per file, then an interleaved stream as a client sends it.
  write("imu_batch", stream_of({imu_packet(imu_batch(6, kT0))}));
  write("lidar_scan", stream_of({lidar_packet(lidar_scan(8, kT0))}));
  {
    auto s = lidar_scan(4, kT0);  // stride 32: 10 bytes of padding per record
    std::string padded;
    for (int i = 0; i < 4; ++i)
      padded += s.points().substr(i * 24, 24) + std::string(8, '\x7f');
    s.set_point_stride(32);
    s.set_points(padded);
    write("lidar_stride32", stream_of({lidar_packet(s)}));
  }
  write("image_rgb8", stream_of({image_packet(raw_image(v1::IMAGE_ENCODING_RGB8, 4, 3, 3, kT0))}));
  write("image_bgr8", stream_of({image_packet(raw_image(v1::IMAGE_ENCODING_BGR8, 2, 2, 3, kT0))}));
  write("image_mono8",
        stream_of({image_packet(raw_image(v1::IMAGE_ENCODING_MONO8, 5, 4, 1, kT0))}));
  write("image_jpeg_header",
        stream_of({image_packet(compressed_image(v1::IMAGE_ENCODING_JPEG, kJpegHead, kT0))}));
  write("image_png_header",
        stream_of({image_packet(compressed_image(v1::IMAGE_ENCODING_PNG, kPngHead, kT0))}));
  write("mixed_stream",
        stream_of({imu_packet(imu_batch(3, kT0)), lidar_packet(lidar_scan(3, kT0)),
                   imu_packet(imu_batch(3, kT0 + 15'000'000)),
                   image_packet(raw_image(v1::IMAGE_ENCODING_MONO8, 2, 2, 1, kT0 + 20'000'000)),
                   lidar_packet(lidar_scan(2, kT0 + 100'000'000)), v1::SensorPacket()}));
  write("sensor_config", rig(true));
  write("sensor_config_lio", rig(false));
  {
    v1::CreateSessionRequest r;
    r.set_name("lab");
    *r.mutable_sensors() = rig(true);
    write("create_session", r);
  }

  // Malformed packets: one check each.
  {
    auto s = lidar_scan(3, kT0);
    s.set_point_stride(16);
    write("bad_lidar_stride", stream_of({lidar_packet(s)}));
    s = lidar_scan(3, kT0);
    s.set_point_count(4);
    write("bad_lidar_size_mismatch", stream_of({lidar_packet(s)}));
    s = lidar_scan(3, kT0);
    const float nan = std::nanf("");
    std::string pts = s.points();
    std::memcpy(pts.data() + 24 + 4, &nan, 4);
    s.set_points(pts);
    write("bad_lidar_nan", stream_of({lidar_packet(s)}));
    s = lidar_scan(0, kT0);
    s.set_point_count(3'000'000);
    write("bad_lidar_huge_count", stream_of({lidar_packet(s)}));
    s = lidar_scan(2, kT0);
    s.set_point_count(0x40000000);  // count * stride wraps in 32 bits
    s.set_point_stride(0x40);
    write("bad_lidar_wrapping_size", stream_of({lidar_packet(s)}));
    s = lidar_scan(2, std::numeric_limits<std::int64_t>::max());
    write("bad_lidar_stamp_max", stream_of({lidar_packet(s)}));
    s = lidar_scan(2, 0);
    write("bad_lidar_stamp_zero", stream_of({lidar_packet(s)}));
  }
  {
    auto b = imu_batch(3, kT0);
    b.mutable_samples(1)->mutable_linear_acceleration()->set_y(kNaN);
    write("bad_imu_nan", stream_of({imu_packet(b)}));
    b = imu_batch(3, kT0);
    b.mutable_samples(2)->set_stamp_ns(kT0 - 1);
    write("bad_imu_backwards", stream_of({imu_packet(b)}));
    b = imu_batch(2, kT0);
    b.mutable_samples(0)->set_stamp_ns(std::numeric_limits<std::int64_t>::min());
    b.set_accel_unit(static_cast<v1::AccelUnit>(7));  // an enum value this build does not know
    write("bad_imu_stamp_min", stream_of({imu_packet(b)}));
  }
  {
    auto m = raw_image(v1::IMAGE_ENCODING_RGB8, 2, 2, 3, kT0);
    m.set_encoding(static_cast<v1::ImageEncoding>(9));
    write("bad_image_unknown_encoding", stream_of({image_packet(m)}));
    m = raw_image(v1::IMAGE_ENCODING_RGB8, 2, 2, 3, kT0);
    m.set_width(100'000);
    write("bad_image_huge", stream_of({image_packet(m)}));
    m = raw_image(v1::IMAGE_ENCODING_MONO8, 3, 3, 1, kT0);
    m.set_height(4);
    write("bad_image_size_mismatch", stream_of({image_packet(m)}));
    m = raw_image(v1::IMAGE_ENCODING_RGB8, 0x10000, 0x10000, 0, kT0);
    write("bad_image_wrapping_size", stream_of({image_packet(m)}));  // 2^32 * 3 bytes wanted
    write("bad_image_jpeg_signature",
          stream_of({image_packet(compressed_image(v1::IMAGE_ENCODING_JPEG, kPngHead, kT0))}));
    write("bad_image_png_short", stream_of({image_packet(compressed_image(
                                     v1::IMAGE_ENCODING_PNG, kPngHead.substr(0, 8), kT0))}));
  }
  // Stamps backwards and repeated across packets: the stream-order check.
  write("bad_stream_order",
        stream_of({lidar_packet(lidar_scan(1, kT0 + 100)), lidar_packet(lidar_scan(1, kT0)),
                   lidar_packet(lidar_scan(1, kT0 + 100)), imu_packet(imu_batch(2, kT0)),
                   imu_packet(imu_batch(1, kT0 + 5'000'000)), imu_packet(imu_batch(1, kT0)),
                   image_packet(raw_image(v1::IMAGE_ENCODING_MONO8, 1, 1, 1, kT0)),
                   image_packet(raw_image(v1::IMAGE_ENCODING_MONO8, 1, 1, 1, kT0))}));
  // Malformed rigs.
  {
    auto c = rig(true);
    c.mutable_t_imu_lidar()->mutable_rotation()->set_w(2.0);
    write("bad_config_quaternion", c);
    c = rig(true);
    c.mutable_camera()->set_fx(kNaN);
    write("bad_config_nan_fx", c);
    c = rig(true);
    c.mutable_camera()->add_distortion(0.0);
    write("bad_config_distortion6", c);
    c = rig(true);
    c.mutable_camera()->set_model("fisheye");
    write("bad_config_model", c);
    c = rig(false);
    c.set_lidar_time_offset_ns(std::numeric_limits<std::int64_t>::min());
    write("bad_config_offset_min", c);
    c = rig(false);
    c.mutable_imu_noise()->set_rate_hz(-1.0);
    write("bad_config_rate", c);
    c = rig(false);
    c.mutable_t_imu_lidar()->mutable_translation()->set_x(std::numeric_limits<double>::infinity());
    write("bad_config_inf_translation", c);
  }
  // Not a message at all, and a valid one cut short.
  write("empty", std::string());
  write("truncated_mixed",
        stream_of({imu_packet(imu_batch(3, kT0)), lidar_packet(lidar_scan(3, kT0))})
            .SerializeAsString()
            .substr(0, 90));
  std::printf("wrote %d seeds to %s\n", g_count, g_dir.c_str());
  return 0;
}
