// Fuzz target for the proto -> sensors decoder (server/sensors/proto_conversion.cpp) and the
// ingest stamp-order check (server/sensors/stream_order.cpp). It does what the server does
// with bytes from a client: parse a StreamSensorsRequest and decode every packet as the
// StreamSensors handler does, then parse the same bytes as a CreateSessionRequest and a
// SensorConfig and decode the rig.
//
// A bug is: a crash or sanitizer report, an exception other than the documented one
// (PacketError for packets, core::InputError for configs), or a decoded value that breaks
// the postconditions in proto_conversion.hpp or does not survive to_proto -> from_proto.
//
// Built twice (tests/fuzz/CMakeLists.txt): as a libFuzzer binary with clang, and with the
// main compiler together with replay_main.cpp, which feeds it corpus files.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <typeinfo>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "rmgs/v1/slam.pb.h"
#include "sensors/proto_conversion.hpp"
#include "sensors/stream_order.hpp"

namespace {

using namespace rmgs;

[[noreturn]] void fail(const char* what, const char* detail) {
  std::fprintf(stderr, "fuzz_sensor_packets: %s: %s\n", what, detail);
  std::fflush(stderr);
  std::abort();
}

// Checked in every build type (the replay driver is built with NDEBUG).
#define FUZZ_CHECK(cond)                              \
  do {                                                \
    if (!(cond)) fail("postcondition failed", #cond); \
  } while (false)

// Runs decode(); returns its value, or nothing when it threw the documented rejection E.
// Any other exception is a bug: the server would turn it into an error for the whole stream
// (or an INTERNAL status) instead of counting one bad packet.
template <class E, class F>
auto decode_or_reject(F&& decode) -> std::optional<decltype(decode())> {
  try {
    return decode();
  } catch (const E& e) {
    if (std::strlen(e.what()) == 0) fail("rejection without a message", typeid(E).name());
    return std::nullopt;
  } catch (const std::exception& e) {
    fail("unexpected exception", e.what());
  } catch (...) {
    fail("unexpected exception", "not a std::exception");
  }
}

bool finite3(const Eigen::Vector3d& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

bool same_points(const std::vector<sensors::LidarPoint>& a,
                 const std::vector<sensors::LidarPoint>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto& p = a[i];
    const auto& q = b[i];
    // Bitwise for the floats: the wire format is a copy of the bytes, -0.0 included.
    if (std::memcmp(&p.x, &q.x, 4) != 0 || std::memcmp(&p.y, &q.y, 4) != 0 ||
        std::memcmp(&p.z, &q.z, 4) != 0 || std::memcmp(&p.intensity, &q.intensity, 4) != 0 ||
        p.offset_ns != q.offset_ns || p.ring != q.ring || p.tag != q.tag)
      return false;
  }
  return true;
}

void check_imu(const v1::ImuBatch& in, const std::vector<sensors::ImuSample>& out) {
  FUZZ_CHECK(out.size() == static_cast<std::size_t>(in.samples_size()));
  sensors::TimeNs last = 0;
  for (const auto& s : out) {
    FUZZ_CHECK(s.stamp > 0 && s.stamp >= last);
    FUZZ_CHECK(finite3(s.gyro) && finite3(s.accel));
    last = s.stamp;
  }
  const auto again = decode_or_reject<sensors::PacketError>(
      [&] { return sensors::from_proto(sensors::to_proto(out)); });
  FUZZ_CHECK(again.has_value() && again->size() == out.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    FUZZ_CHECK((*again)[i].stamp == out[i].stamp && (*again)[i].gyro == out[i].gyro &&
               (*again)[i].accel == out[i].accel && (*again)[i].unit == out[i].unit);
}

void check_lidar(const v1::LidarScan& in, const sensors::LidarScan& out) {
  FUZZ_CHECK(out.stamp > 0 && out.stamp == in.stamp_ns());
  FUZZ_CHECK(out.points.size() == in.point_count());
  FUZZ_CHECK(out.points.size() <= sensors::kMaxPointsPerScan);
  for (const auto& p : out.points)
    FUZZ_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
               std::isfinite(p.intensity));
  // The synchronizer cuts scans at end_stamp(); it must not overflow (UBSan) or wrap.
  FUZZ_CHECK(out.end_stamp() >= out.stamp);
  const auto again = decode_or_reject<sensors::PacketError>(
      [&] { return sensors::from_proto(sensors::to_proto(out)); });
  FUZZ_CHECK(again.has_value() && again->stamp == out.stamp && again->frame_id == out.frame_id &&
             same_points(again->points, out.points));
}

void check_image(const v1::CameraImage& in, const sensors::CameraImage& out) {
  FUZZ_CHECK(out.stamp > 0 && out.stamp == in.stamp_ns());
  FUZZ_CHECK(out.width > 0 && out.height > 0 && out.width <= sensors::kMaxImageSide &&
             out.height <= sensors::kMaxImageSide);
  FUZZ_CHECK(out.data.size() == in.data().size());
  std::size_t ch = 0;
  if (out.encoding == sensors::ImageEncoding::kRgb8 ||
      out.encoding == sensors::ImageEncoding::kBgr8)
    ch = 3;
  else if (out.encoding == sensors::ImageEncoding::kMono8)
    ch = 1;
  if (ch > 0) FUZZ_CHECK(out.data.size() == std::size_t{out.width} * out.height * ch);
  const auto again = decode_or_reject<sensors::PacketError>(
      [&] { return sensors::from_proto(sensors::to_proto(out)); });
  FUZZ_CHECK(again.has_value() && again->stamp == out.stamp && again->encoding == out.encoding &&
             again->width == out.width && again->height == out.height &&
             again->held_out == out.held_out && again->data == out.data);
}

void check_config(const sensors::SensorConfig& c) {
  constexpr sensors::TimeNs kSecond = 1'000'000'000;
  FUZZ_CHECK(c.lidar_time_offset_ns >= -kSecond && c.lidar_time_offset_ns <= kSecond);
  FUZZ_CHECK(c.camera_time_offset_ns >= -kSecond && c.camera_time_offset_ns <= kSecond);
  FUZZ_CHECK(std::isfinite(c.lidar_blind_range_m) && c.lidar_blind_range_m >= 0);
  FUZZ_CHECK(std::isfinite(c.imu_noise.rate_hz) && c.imu_noise.rate_hz > 0);
  // The densities are the filter's process noise (propagation_config_from_noise).
  FUZZ_CHECK(c.imu_noise.gyro_noise_density > 0 && c.imu_noise.accel_noise_density > 0);
  FUZZ_CHECK(c.imu_noise.gyro_bias_random_walk >= 0 && c.imu_noise.accel_bias_random_walk >= 0);
  FUZZ_CHECK(c.T_imu_lidar.matrix().allFinite());
  if (c.has_camera) {
    FUZZ_CHECK(c.camera.fx > 0 && c.camera.fy > 0 && c.camera.width > 0 && c.camera.height > 0);
    FUZZ_CHECK(c.T_imu_camera.matrix().allFinite());
  }
  // A rig the server accepted is stored and sent back; it must decode again.
  const auto again =
      decode_or_reject<core::InputError>([&] { return sensors::from_proto(sensors::to_proto(c)); });
  FUZZ_CHECK(again.has_value() && again->has_camera == c.has_camera &&
             again->lidar_time_offset_ns == c.lidar_time_offset_ns &&
             again->camera_time_offset_ns == c.camera_time_offset_ns &&
             again->camera.distortion == c.camera.distortion);
}

// Mirrors StreamOrderCheck's documented rule; the check must agree with it and, after a
// rejection, leave its state as it was.
class OrderModel {
 public:
  void feed(const sensors::SensorPacket& p) {
    const sensors::TimeNs t = sensors::packet_stamp(p);
    sensors::TimeNs& last = p.index() == 0 ? imu_ : p.index() == 1 ? lidar_ : image_;
    const bool want = p.index() == 0 ? t >= last : t > last;
    const bool got = decode_or_reject<sensors::PacketError>([&] {
                       check_.check(p);
                       return true;
                     }).has_value();
    FUZZ_CHECK(got == want);
    if (got) last = t;
  }

 private:
  sensors::StreamOrderCheck check_;
  sensors::TimeNs imu_ = 0, lidar_ = 0, image_ = 0;
};

// The StreamSensors handler (server/service/slam_service.cpp): packets are rejected one by
// one with PacketError and the stream goes on.
void decode_stream(const v1::StreamSensorsRequest& req) {
  OrderModel order;
  for (const v1::SensorPacket& p : req.packets()) {
    switch (p.payload_case()) {
      case v1::SensorPacket::kImu:
        if (auto s = decode_or_reject<sensors::PacketError>(
                [&] { return sensors::from_proto(p.imu()); })) {
          check_imu(p.imu(), *s);
          for (const auto& i : *s)
            order.feed(i);
        }
        break;
      case v1::SensorPacket::kLidar:
        if (auto s = decode_or_reject<sensors::PacketError>(
                [&] { return sensors::from_proto(p.lidar()); })) {
          check_lidar(p.lidar(), *s);
          order.feed(std::move(*s));
        }
        break;
      case v1::SensorPacket::kImage:
        if (auto s = decode_or_reject<sensors::PacketError>(
                [&] { return sensors::from_proto(p.image()); })) {
          check_image(p.image(), *s);
          order.feed(std::move(*s));
        }
        break;
      default:
        break;  // no payload: the handler counts it, nothing to decode
    }
  }
}

void decode_config(const v1::SensorConfig& in) {
  if (auto c = decode_or_reject<core::InputError>([&] { return sensors::from_proto(in); }))
    check_config(*c);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Invalid UTF-8 in a string field fails the parse with a log line; at fuzzing rates that
  // is only noise (a null handler discards it).
  static const bool quiet = (google::protobuf::SetLogHandler(nullptr), true);
  (void)quiet;
  if (size > static_cast<std::size_t>(std::numeric_limits<int>::max())) return 0;
  const int n = static_cast<int>(size);

  v1::StreamSensorsRequest stream;
  if (stream.ParseFromArray(data, n)) decode_stream(stream);
  v1::CreateSessionRequest create;
  if (create.ParseFromArray(data, n) && create.has_sensors()) decode_config(create.sensors());
  v1::SensorConfig config;
  if (config.ParseFromArray(data, n)) decode_config(config);
  return 0;
}
