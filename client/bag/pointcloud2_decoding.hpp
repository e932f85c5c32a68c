// Decoding of sensor_msgs/PointCloud2 payloads into a LidarScan, on a ROS-free view of the
// message so that it can be tested without a bag.
//
// Fields: x, y, z (any numeric type, metres; points with a non-finite coordinate are
// dropped), intensity (else reflectivity; else 0), ring (else line), tag; per-point time
// from the configured field or, with "auto", the first of t, time, timestamp, offset_time
// present (none: every point gets the header stamp).
//
// Time unit ("auto" or s | ms | us | ns), chosen once per cloud:
//   - integer fields are nanoseconds (Ouster `t`, Livox `offset_time`: uint32 ns);
//   - float fields are seconds (Velodyne `time`: float32 s relative; Hesai/Robosense
//     `timestamp`: float64 s absolute), unless the largest magnitude is >= 1e15, which only
//     nanoseconds since the epoch reach (livox_ros_driver2 `timestamp`: float64 ns).
// After scaling to ns, times whose largest magnitude is >= 1e17 ns (1973) are absolute
// epoch times; smaller ones are relative to the header stamp (and may be negative, as with
// drivers that stamp a scan at its end). The scan stamp is the earliest point (relative
// times: the earlier of it and the header stamp), so every offset_ns is >= 0.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sensors/types.hpp"

namespace rmgs::bag {

// sensor_msgs/PointField datatypes.
enum PointFieldType : std::uint8_t {
  kInt8 = 1,
  kUint8 = 2,
  kInt16 = 3,
  kUint16 = 4,
  kInt32 = 5,
  kUint32 = 6,
  kFloat32 = 7,
  kFloat64 = 8,
};

struct PointFieldDesc {
  std::string name;
  std::uint32_t offset = 0;   // bytes within a point
  std::uint8_t datatype = 0;  // PointFieldType
  std::uint32_t count = 1;
};

// Borrows `data`; the caller keeps the message alive while decoding.
struct PointCloud2View {
  core::TimeNs header_stamp = 0;
  std::string frame_id;
  std::uint32_t height = 0, width = 0;
  std::vector<PointFieldDesc> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;  // bytes
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

// Throws core::InputError for an inconsistent layout, a missing x/y/z or configured time
// field, an unknown unit, big-endian data, or a time span beyond 4.29 s (uint32 ns).
sensors::LidarScan decode_pointcloud2(const PointCloud2View& cloud,
                                      const std::string& time_field = "auto",
                                      const std::string& time_unit = "auto");

}  // namespace rmgs::bag
