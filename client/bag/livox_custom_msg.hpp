// livox_ros_driver/CustomMsg and CustomPoint as ROS1 messages (internal to rmgs_bag: this
// header includes ROS). The definitions are the text genmsg produces from Livox's .msg files
// (comments included), so python rosbag regenerates the classes from our bags and the MD5
// sums match the ones FAST-LIVO2 recordings carry.
#pragma once

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <std_msgs/Header.h>

#include <cstdint>
#include <cstring>
#include <vector>

namespace livox_ros_driver {

struct CustomPoint {
  std::uint32_t offset_time = 0;  // ns since CustomMsg::timebase
  float x = 0, y = 0, z = 0;      // metres, LiDAR frame
  std::uint8_t reflectivity = 0;  // 0..255
  std::uint8_t tag = 0;           // Livox return tag
  std::uint8_t line = 0;          // laser (line) index
};

struct CustomMsg {
  std_msgs::Header header;
  std::uint64_t timebase = 0;  // ns since the epoch: time of the first point
  std::uint32_t point_num = 0;
  std::uint8_t lidar_id = 0;
  std::uint8_t rsvd[3] = {0, 0, 0};
  std::vector<CustomPoint> points;
};

// Serialized size of one CustomPoint: uint32 + 3 float32 + 3 uint8, no padding.
constexpr std::uint32_t kCustomPointWireSize = 19;

inline const char* custom_point_definition() {
  return "# Livox costom pointcloud format.\n"
         "\n"
         "uint32 offset_time      # offset time relative to the base time\n"
         "float32 x               # X axis, unit:m\n"
         "float32 y               # Y axis, unit:m\n"
         "float32 z               # Z axis, unit:m\n"
         "uint8 reflectivity      # reflectivity, 0~255\n"
         "uint8 tag               # livox tag\n"
         "uint8 line              # laser number in lidar\n"
         "\n";
}

inline const char* custom_msg_definition() {
  return "# Livox publish pointcloud msg format.\n"
         "\n"
         "Header header             # ROS standard message header\n"
         "uint64 timebase           # The time of first point\n"
         "uint32 point_num          # Total number of pointclouds\n"
         "uint8  lidar_id           # Lidar device id number\n"
         "uint8[3]  rsvd            # Reserved use\n"
         "CustomPoint[] points      # Pointcloud data\n"
         "\n"
         "\n"
         "================================================================================\n"
         "MSG: std_msgs/Header\n"
         "# Standard metadata for higher-level stamped data types.\n"
         "# This is generally used to communicate timestamped data \n"
         "# in a particular coordinate frame.\n"
         "# \n"
         "# sequence ID: consecutively increasing ID \n"
         "uint32 seq\n"
         "#Two-integer timestamp that is expressed as:\n"
         "# * stamp.sec: seconds (stamp_secs) since epoch (in Python the variable is called "
         "'secs')\n"
         "# * stamp.nsec: nanoseconds since stamp_secs (in Python the variable is called 'nsecs')\n"
         "# time-handling sugar is provided by the client library\n"
         "time stamp\n"
         "#Frame this data is associated with\n"
         "string frame_id\n"
         "\n"
         "================================================================================\n"
         "MSG: livox_ros_driver/CustomPoint\n"
         "# Livox costom pointcloud format.\n"
         "\n"
         "uint32 offset_time      # offset time relative to the base time\n"
         "float32 x               # X axis, unit:m\n"
         "float32 y               # Y axis, unit:m\n"
         "float32 z               # Z axis, unit:m\n"
         "uint8 reflectivity      # reflectivity, 0~255\n"
         "uint8 tag               # livox tag\n"
         "uint8 line              # laser number in lidar\n"
         "\n";
}

}  // namespace livox_ros_driver

namespace ros {
namespace message_traits {

template <>
struct IsMessage<livox_ros_driver::CustomPoint> : TrueType {};
template <>
struct IsFixedSize<livox_ros_driver::CustomPoint> : TrueType {};
template <>
struct MD5Sum<livox_ros_driver::CustomPoint> {
  static const char* value() { return "109a3cc548bb1f96626be89a5008bd6d"; }
  static const char* value(const livox_ros_driver::CustomPoint&) { return value(); }
  static const uint64_t static_value1 = 0x109a3cc548bb1f96ULL;
  static const uint64_t static_value2 = 0x626be89a5008bd6dULL;
};
template <>
struct DataType<livox_ros_driver::CustomPoint> {
  static const char* value() { return "livox_ros_driver/CustomPoint"; }
  static const char* value(const livox_ros_driver::CustomPoint&) { return value(); }
};
template <>
struct Definition<livox_ros_driver::CustomPoint> {
  static const char* value() { return livox_ros_driver::custom_point_definition(); }
  static const char* value(const livox_ros_driver::CustomPoint&) { return value(); }
};

template <>
struct IsMessage<livox_ros_driver::CustomMsg> : TrueType {};
template <>
struct IsFixedSize<livox_ros_driver::CustomMsg> : FalseType {};
template <>
struct HasHeader<livox_ros_driver::CustomMsg> : TrueType {};
template <>
struct MD5Sum<livox_ros_driver::CustomMsg> {
  static const char* value() { return "e4d6829bdfe657cb6c21a746c86b21a6"; }
  static const char* value(const livox_ros_driver::CustomMsg&) { return value(); }
  static const uint64_t static_value1 = 0xe4d6829bdfe657cbULL;
  static const uint64_t static_value2 = 0x6c21a746c86b21a6ULL;
};
template <>
struct DataType<livox_ros_driver::CustomMsg> {
  static const char* value() { return "livox_ros_driver/CustomMsg"; }
  static const char* value(const livox_ros_driver::CustomMsg&) { return value(); }
};
template <>
struct Definition<livox_ros_driver::CustomMsg> {
  static const char* value() { return livox_ros_driver::custom_msg_definition(); }
  static const char* value(const livox_ros_driver::CustomMsg&) { return value(); }
};

}  // namespace message_traits

namespace serialization {

template <>
struct Serializer<livox_ros_driver::CustomPoint> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.offset_time);
    stream.next(m.x);
    stream.next(m.y);
    stream.next(m.z);
    stream.next(m.reflectivity);
    stream.next(m.tag);
    stream.next(m.line);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};

// Points are (de)serialized as one block of 19-byte records: a scan holds ~24k points at
// 10 Hz and the simulator writes through this path, so per-field stream calls are avoided.
template <>
struct Serializer<livox_ros_driver::CustomMsg> {
  template <typename Stream>
  static void write(Stream& stream, const livox_ros_driver::CustomMsg& m) {
    stream.next(m.header);
    stream.next(m.timebase);
    stream.next(m.point_num);
    stream.next(m.lidar_id);
    for (std::uint8_t b : m.rsvd)
      stream.next(b);
    const auto n = static_cast<std::uint32_t>(m.points.size());
    stream.next(n);
    std::uint8_t* out = stream.advance(n * livox_ros_driver::kCustomPointWireSize);
    for (const auto& p : m.points) {
      std::memcpy(out + 0, &p.offset_time, 4);
      std::memcpy(out + 4, &p.x, 4);
      std::memcpy(out + 8, &p.y, 4);
      std::memcpy(out + 12, &p.z, 4);
      out[16] = p.reflectivity;
      out[17] = p.tag;
      out[18] = p.line;
      out += livox_ros_driver::kCustomPointWireSize;
    }
  }

  template <typename Stream>
  static void read(Stream& stream, livox_ros_driver::CustomMsg& m) {
    stream.next(m.header);
    stream.next(m.timebase);
    stream.next(m.point_num);
    stream.next(m.lidar_id);
    for (std::uint8_t& b : m.rsvd)
      stream.next(b);
    std::uint32_t n = 0;
    stream.next(n);
    // Refuse a bogus count before allocating (and before n * 19 can wrap around).
    if (static_cast<std::uint64_t>(n) * livox_ros_driver::kCustomPointWireSize > stream.getLength())
      throw StreamOverrunException("CustomMsg point count exceeds the message size");
    const std::uint8_t* in = stream.advance(n * livox_ros_driver::kCustomPointWireSize);
    m.points.resize(n);
    for (auto& p : m.points) {
      std::memcpy(&p.offset_time, in + 0, 4);
      std::memcpy(&p.x, in + 4, 4);
      std::memcpy(&p.y, in + 8, 4);
      std::memcpy(&p.z, in + 12, 4);
      p.reflectivity = in[16];
      p.tag = in[17];
      p.line = in[18];
      in += livox_ros_driver::kCustomPointWireSize;
    }
  }

  static std::uint32_t serializedLength(const livox_ros_driver::CustomMsg& m) {
    return serializationLength(m.header) + 8 + 4 + 1 + 3 + 4 +
           static_cast<std::uint32_t>(m.points.size()) * livox_ros_driver::kCustomPointWireSize;
  }
};

}  // namespace serialization
}  // namespace ros
