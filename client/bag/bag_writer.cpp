#include "bag/bag_writer.hpp"

#include <rosbag/bag.h>

#include <map>

#include "bag/message_conversion.hpp"
#include "core/error.hpp"

namespace rmgs::bag {

struct BagWriter::Impl {
  std::string path;
  DatasetConfig dataset;
  rosbag::Bag bag;
  bool open = false;
  std::uint32_t lidar_seq = 0, imu_seq = 0, camera_seq = 0;
  // rosbag keeps one connection (one type) per topic when writing; mixing types on a topic
  // would label messages with the wrong type, so the first type written wins.
  std::map<std::string, std::string> type_of_topic;

  [[noreturn]] void fail(const std::string& what) const {
    throw core::InputError("bag " + path + ": " + what);
  }

  // The topic a sensor is written to; refuses a missing topic or a conflicting type.
  const std::string& topic_for(const std::string& topic, const std::string& configured_type,
                               const char* type, const char* sensor) {
    if (!open) fail("write after close");
    if (topic.empty())
      fail(std::string("dataset '") + dataset.name + "' has no " + sensor + " topic");
    if (configured_type != "auto" && configured_type != type)
      fail(std::string("cannot write ") + type + " to " + topic + ": the dataset config says " +
           configured_type);
    const auto [it, inserted] = type_of_topic.try_emplace(topic, type);
    if (!inserted && it->second != type)
      fail(std::string("cannot write ") + type + " to " + topic + ", which already holds " +
           it->second + " (one type per topic)");
    return topic;
  }

  template <class M>
  void write_message(const std::string& topic, core::TimeNs stamp, core::TimeNs record_time,
                     const M& msg) {
    const ros::Time t = detail::to_ros_time(record_time != 0 ? record_time : stamp);
    try {
      bag.write(topic, t, msg);
    } catch (const std::exception& e) {
      fail("writing " + topic + " failed: " + e.what());
    }
  }
};

BagWriter::BagWriter(const std::string& path, const DatasetConfig& dataset,
                     BagCompression compression)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->dataset = dataset;
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    impl_->fail(std::string("cannot be written: ") + e.what());
  }
  switch (compression) {
    case BagCompression::kNone:
      impl_->bag.setCompression(rosbag::compression::Uncompressed);
      break;
    case BagCompression::kLz4:
      impl_->bag.setCompression(rosbag::compression::LZ4);
      break;
    case BagCompression::kBz2:
      impl_->bag.setCompression(rosbag::compression::BZ2);
      break;
  }
  impl_->open = true;
}

BagWriter::~BagWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; call close() to see the error.
  }
}

void BagWriter::write(const sensors::ImuSample& s, core::TimeNs record_time) {
  Impl& d = *impl_;
  const auto& topic = d.topic_for(d.dataset.imu_topic, d.dataset.imu_type, kImuType, "imu");
  d.write_message(topic, s.stamp, record_time,
                  detail::imu_to_ros(s, d.dataset.imu_accel_unit, d.imu_seq++));
}

void BagWriter::write(const sensors::LidarScan& s, core::TimeNs record_time) {
  Impl& d = *impl_;
  // PointCloud2 only when the dataset names that type; "auto" keeps FAST-LIVO2's CustomMsg.
  const bool pointcloud2 = d.dataset.lidar_type == kPointCloud2Type;
  const auto& topic = d.topic_for(d.dataset.lidar_topic, d.dataset.lidar_type,
                                  pointcloud2 ? kPointCloud2Type : kCustomMsgType, "lidar");
  if (pointcloud2)
    d.write_message(topic, s.stamp, record_time, detail::pointcloud2_to_ros(s, d.lidar_seq++));
  else
    d.write_message(topic, s.stamp, record_time, detail::scan_to_ros(s, d.lidar_seq++));
}

void BagWriter::write(const sensors::CameraImage& s, core::TimeNs record_time) {
  Impl& d = *impl_;
  const bool compressed =
      s.encoding == sensors::ImageEncoding::kJpeg || s.encoding == sensors::ImageEncoding::kPng;
  const auto& topic = d.topic_for(d.dataset.camera_topic, d.dataset.camera_type,
                                  compressed ? kCompressedImageType : kImageType, "camera");
  if (compressed)
    d.write_message(topic, s.stamp, record_time, detail::compressed_to_ros(s, d.camera_seq++));
  else
    d.write_message(topic, s.stamp, record_time, detail::raw_to_ros(s, d.camera_seq++));
}

void BagWriter::write(const sensors::SensorPacket& p) {
  std::visit([this](const auto& v) { write(v, 0); }, p);
}

void BagWriter::close() {
  Impl& d = *impl_;
  if (!d.open) return;
  d.open = false;
  try {
    d.bag.close();
  } catch (const std::exception& e) {
    d.fail(std::string("closing failed: ") + e.what());
  }
}

}  // namespace rmgs::bag
