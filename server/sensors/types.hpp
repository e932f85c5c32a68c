// In-memory sensor data, as the server and the bag/simulator tools exchange it.
// Frames and units follow DESIGN.md §4; every stamp is int64 ns since the Unix epoch.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "core/time.hpp"

namespace rmgs::sensors {

using core::TimeNs;

enum class AccelUnit : std::uint8_t {
  kUnknown,  // detected by the IMU initializer from the static mean
  kMetersPerSecond2,
  kG,  // multiples of standard gravity (Livox IMUs)
};

// Standard gravity, m/s², for converting readings given in g.
constexpr double kStandardGravity = 9.80665;

struct ImuSample {
  TimeNs stamp = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // rad/s, IMU frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // specific force, in `unit`, IMU frame
  AccelUnit unit = AccelUnit::kUnknown;
};

// One LiDAR return, in the LiDAR frame.
struct LidarPoint {
  float x = 0, y = 0, z = 0;    // metres
  float intensity = 0;          // reflectivity, sensor units (Livox: 0..255)
  std::uint32_t offset_ns = 0;  // time since the scan's stamp
  std::uint8_t ring = 0;        // line / ring index
  std::uint8_t tag = 0;         // Livox return tag
};

struct LidarScan {
  TimeNs stamp = 0;  // scan start; point i was measured at stamp + points[i].offset_ns
  std::vector<LidarPoint> points;
  std::string frame_id;
  // The time of the latest point (stamp when empty).
  TimeNs end_stamp() const;
};

enum class ImageEncoding : std::uint8_t { kJpeg, kPng, kRgb8, kBgr8, kMono8 };

const char* to_string(ImageEncoding e);

// A camera image as received: compressed bytes or raw pixels, not yet decoded.
struct CameraImage {
  TimeNs stamp = 0;
  ImageEncoding encoding = ImageEncoding::kJpeg;
  std::uint32_t width = 0;   // pixels
  std::uint32_t height = 0;  // pixels
  std::vector<std::uint8_t> data;
  bool held_out = false;  // an evaluation view: never trained on
};

// One item of a time-ordered sensor stream.
using SensorPacket = std::variant<ImuSample, LidarScan, CameraImage>;

// The stamp a stream is ordered by: sample time, scan start, image time.
TimeNs packet_stamp(const SensorPacket& p);

// The memory a packet holds (bytes; its payload and the variant itself), for the byte
// budget of the ingest queue.
std::size_t packet_bytes(const SensorPacket& p);

}  // namespace rmgs::sensors
