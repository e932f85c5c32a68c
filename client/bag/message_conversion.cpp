#include "bag/message_conversion.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

#include "bag/compressed_image_size.hpp"
#include "bag/pointcloud2_decoding.hpp"
#include "core/error.hpp"

namespace rmgs::bag::detail {
namespace {

// Frame ids as FAST-LIVO2's Avia recordings use them.
constexpr const char* kLidarFrame = "livox_frame";
constexpr const char* kImuFrame = "livox_frame";
constexpr const char* kCameraFrame = "camera";

std_msgs::Header make_header(core::TimeNs stamp, std::uint32_t seq, const std::string& frame) {
  std_msgs::Header h;
  h.seq = seq;
  h.stamp = to_ros_time(stamp);
  h.frame_id = frame;
  return h;
}

std::uint32_t channels(sensors::ImageEncoding e) {
  return e == sensors::ImageEncoding::kMono8 ? 1 : 3;
}

}  // namespace

core::TimeNs to_ns(const ros::Time& t) {
  return static_cast<core::TimeNs>(t.sec) * 1000000000LL + t.nsec;
}

ros::Time to_ros_time(core::TimeNs ns) {
  if (ns < 1)
    throw core::InputError("stamp " + std::to_string(ns) +
                           " ns cannot be stored in a ROS bag (must be > 0)");
  if (ns / 1000000000LL > static_cast<core::TimeNs>(UINT32_MAX))
    throw core::InputError("stamp " + std::to_string(ns) + " ns is beyond ROS time (2106)");
  ros::Time t;
  t.sec = static_cast<std::uint32_t>(ns / 1000000000LL);
  t.nsec = static_cast<std::uint32_t>(ns % 1000000000LL);
  return t;
}

sensors::ImuSample imu_from_ros(const sensor_msgs::Imu& m, sensors::AccelUnit unit) {
  sensors::ImuSample s;
  s.stamp = to_ns(m.header.stamp);
  s.gyro = {m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z};
  s.accel = {m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z};
  s.unit = unit;
  if (!s.gyro.allFinite() || !s.accel.allFinite())
    throw core::InputError("sensor_msgs/Imu with a non-finite angular velocity or acceleration");
  return s;
}

sensors::LidarScan scan_from_ros(const livox_ros_driver::CustomMsg& m) {
  sensors::LidarScan s;
  s.stamp = m.timebase != 0 ? static_cast<core::TimeNs>(m.timebase) : to_ns(m.header.stamp);
  s.frame_id = m.header.frame_id;
  s.points.resize(m.points.size());
  for (std::size_t i = 0; i < m.points.size(); ++i) {
    const auto& p = m.points[i];
    auto& q = s.points[i];
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.intensity = p.reflectivity;
    q.offset_ns = p.offset_time;
    q.ring = p.line;
    q.tag = p.tag;
  }
  return s;
}

sensors::LidarScan scan_from_ros(const sensor_msgs::PointCloud2& m, const std::string& time_field,
                                 const std::string& time_unit) {
  PointCloud2View v;
  v.header_stamp = to_ns(m.header.stamp);
  v.frame_id = m.header.frame_id;
  v.height = m.height;
  v.width = m.width;
  v.is_bigendian = m.is_bigendian != 0;
  v.point_step = m.point_step;
  v.row_step = m.row_step;
  v.data = m.data.data();
  v.data_size = m.data.size();
  for (const auto& f : m.fields)
    v.fields.push_back({f.name, f.offset, f.datatype, f.count});
  return decode_pointcloud2(v, time_field, time_unit);
}

sensors::CameraImage image_from_ros(const sensor_msgs::Image& m) {
  sensors::CameraImage s;
  s.stamp = to_ns(m.header.stamp);
  if (m.encoding == "rgb8")
    s.encoding = sensors::ImageEncoding::kRgb8;
  else if (m.encoding == "bgr8")
    s.encoding = sensors::ImageEncoding::kBgr8;
  else if (m.encoding == "mono8" || m.encoding == "8UC1")
    s.encoding = sensors::ImageEncoding::kMono8;
  else
    throw core::InputError("sensor_msgs/Image encoding '" + m.encoding +
                           "' is not supported (rgb8, bgr8, mono8)");
  s.width = m.width;
  s.height = m.height;
  const std::size_t row = static_cast<std::size_t>(m.width) * channels(s.encoding);
  if (m.step < row || static_cast<std::size_t>(m.step) * m.height > m.data.size())
    throw core::InputError("sensor_msgs/Image " + std::to_string(m.width) + "x" +
                           std::to_string(m.height) + " " + m.encoding + ": step " +
                           std::to_string(m.step) + " and " + std::to_string(m.data.size()) +
                           " data bytes do not fit");
  if (m.step == row) {
    s.data.assign(m.data.begin(), m.data.begin() + row * m.height);
  } else {
    s.data.resize(row * m.height);
    for (std::uint32_t y = 0; y < m.height; ++y)
      std::copy_n(m.data.begin() + static_cast<std::size_t>(y) * m.step, row,
                  s.data.begin() + y * row);
  }
  return s;
}

sensors::CameraImage image_from_ros(const sensor_msgs::CompressedImage& m) {
  sensors::CameraImage s;
  s.stamp = to_ns(m.header.stamp);
  std::string f = m.format;
  std::transform(f.begin(), f.end(), f.begin(), [](unsigned char c) { return std::tolower(c); });
  if (f.find("compresseddepth") != std::string::npos)
    throw core::InputError("sensor_msgs/CompressedImage format '" + m.format +
                           "': depth images are not supported");
  bool ok = false;
  if (f.find("jpeg") != std::string::npos || f.find("jpg") != std::string::npos) {
    s.encoding = sensors::ImageEncoding::kJpeg;
    ok = jpeg_size(m.data.data(), m.data.size(), s.width, s.height);
  } else if (f.find("png") != std::string::npos) {
    s.encoding = sensors::ImageEncoding::kPng;
    ok = png_size(m.data.data(), m.data.size(), s.width, s.height);
  } else {
    throw core::InputError("sensor_msgs/CompressedImage format '" + m.format +
                           "' is not supported (jpeg, png)");
  }
  if (!ok)
    throw core::InputError("sensor_msgs/CompressedImage (" + std::to_string(m.data.size()) +
                           " bytes) is not a valid " + sensors::to_string(s.encoding) + " stream");
  s.data = m.data;
  return s;
}

sensor_msgs::Imu imu_to_ros(const sensors::ImuSample& s, sensors::AccelUnit target,
                            std::uint32_t seq) {
  using sensors::AccelUnit;
  sensor_msgs::Imu m;
  m.header = make_header(s.stamp, seq, kImuFrame);
  // No orientation estimate: ROS marks that with -1 in the first covariance element.
  m.orientation.w = 1.0;
  m.orientation_covariance[0] = -1.0;
  Eigen::Vector3d a = s.accel;
  if (s.unit == AccelUnit::kG && target == AccelUnit::kMetersPerSecond2)
    a *= sensors::kStandardGravity;
  else if (s.unit == AccelUnit::kMetersPerSecond2 && target == AccelUnit::kG)
    a /= sensors::kStandardGravity;
  m.angular_velocity.x = s.gyro.x();
  m.angular_velocity.y = s.gyro.y();
  m.angular_velocity.z = s.gyro.z();
  m.linear_acceleration.x = a.x();
  m.linear_acceleration.y = a.y();
  m.linear_acceleration.z = a.z();
  return m;
}

livox_ros_driver::CustomMsg scan_to_ros(const sensors::LidarScan& s, std::uint32_t seq) {
  livox_ros_driver::CustomMsg m;
  m.header = make_header(s.stamp, seq, s.frame_id.empty() ? kLidarFrame : s.frame_id);
  m.timebase = static_cast<std::uint64_t>(s.stamp);
  m.point_num = static_cast<std::uint32_t>(s.points.size());
  m.points.resize(s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const auto& p = s.points[i];
    auto& q = m.points[i];
    q.offset_time = p.offset_ns;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    // Reflectivity is a byte on the wire; NaN maps to 0.
    const float r = std::isfinite(p.intensity) ? std::clamp(p.intensity, 0.0f, 255.0f) : 0.0f;
    q.reflectivity = static_cast<std::uint8_t>(std::lround(r));
    q.tag = p.tag;
    q.line = p.ring;
  }
  return m;
}

sensor_msgs::PointCloud2 pointcloud2_to_ros(const sensors::LidarScan& s, std::uint32_t seq) {
  constexpr std::uint32_t kStep = 24;
  sensor_msgs::PointCloud2 m;
  m.header = make_header(s.stamp, seq, s.frame_id.empty() ? kLidarFrame : s.frame_id);
  const auto field = [&m](const char* name, std::uint32_t offset, std::uint8_t type) {
    sensor_msgs::PointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = type;
    f.count = 1;
    m.fields.push_back(f);
  };
  field("x", 0, kFloat32);
  field("y", 4, kFloat32);
  field("z", 8, kFloat32);
  field("intensity", 12, kFloat32);
  field("t", 16, kUint32);
  field("ring", 20, kUint16);
  field("tag", 22, kUint8);
  m.height = 1;
  m.width = static_cast<std::uint32_t>(s.points.size());
  m.is_bigendian = 0;  // memcpy below writes host order; every supported host is little-endian
  m.point_step = kStep;
  m.row_step = kStep * m.width;
  m.data.assign(static_cast<std::size_t>(m.row_step), 0);
  bool dense = true;
  std::uint8_t* out = m.data.data();
  for (const auto& p : s.points) {
    const float xyzi[4] = {p.x, p.y, p.z, p.intensity};
    const std::uint16_t ring = p.ring;
    std::memcpy(out, xyzi, sizeof xyzi);
    std::memcpy(out + 16, &p.offset_ns, 4);
    std::memcpy(out + 20, &ring, 2);
    out[22] = p.tag;
    dense = dense && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    out += kStep;
  }
  m.is_dense = dense ? 1 : 0;
  return m;
}

sensor_msgs::CompressedImage compressed_to_ros(const sensors::CameraImage& s, std::uint32_t seq) {
  sensor_msgs::CompressedImage m;
  m.header = make_header(s.stamp, seq, kCameraFrame);
  m.format = s.encoding == sensors::ImageEncoding::kPng ? "png" : "jpeg";
  m.data = s.data;
  return m;
}

sensor_msgs::Image raw_to_ros(const sensors::CameraImage& s, std::uint32_t seq) {
  const std::size_t row = static_cast<std::size_t>(s.width) * channels(s.encoding);
  if (row * s.height != s.data.size())
    throw core::InputError("raw " + std::string(sensors::to_string(s.encoding)) + " image " +
                           std::to_string(s.width) + "x" + std::to_string(s.height) + " has " +
                           std::to_string(s.data.size()) + " bytes, expected " +
                           std::to_string(row * s.height));
  sensor_msgs::Image m;
  m.header = make_header(s.stamp, seq, kCameraFrame);
  m.width = s.width;
  m.height = s.height;
  m.encoding = sensors::to_string(s.encoding);
  m.is_bigendian = 0;
  m.step = static_cast<std::uint32_t>(row);
  m.data = s.data;
  return m;
}

}  // namespace rmgs::bag::detail
