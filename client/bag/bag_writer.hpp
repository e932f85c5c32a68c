// Writes sensor packets to a ROS1 bag with the dataset's topic names, in FAST-LIVO2's
// message types: LiDAR as livox_ros_driver/CustomMsg (or sensor_msgs/PointCloud2 when the
// dataset's lidar type says so), IMU as sensor_msgs/Imu, images as
// sensor_msgs/CompressedImage (JPEG/PNG) or sensor_msgs/Image (raw).
#pragma once

#include <memory>
#include <string>

#include "bag/dataset_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::bag {

enum class BagCompression { kNone, kLz4, kBz2 };

class BagWriter {
 public:
  // Creates or truncates `path`. Throws core::InputError if it cannot be written.
  BagWriter(const std::string& path, const DatasetConfig& dataset,
            BagCompression compression = BagCompression::kLz4);
  ~BagWriter();  // closes
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  // The header stamp is the packet stamp (ns, > 0); the bag (record) time is `record_time`,
  // or the stamp when it is 0. A recorder writes a message when it arrives, so a faithful
  // bag records a LiDAR scan at its end, not its start stamp. IMU
  // accelerations are rescaled to the dataset's accel unit when the sample's unit and the
  // dataset's are both known, else written as given. LiDAR: CustomMsg timebase = scan
  // stamp, offset_time per point, reflectivity = intensity rounded and clamped to 0..255;
  // PointCloud2 (dataset lidar type sensor_msgs/PointCloud2): header stamp = scan stamp,
  // float32 intensity and uint32 `t` (ns offset) per point, as detail::pointcloud2_to_ros.
  // Throws core::InputError when the dataset has no topic for the sensor, its configured
  // type differs from what would be written, a stamp is out of ROS range, a raw image's
  // size does not match width x height, or the file cannot be written.
  void write(const sensors::ImuSample& s, core::TimeNs record_time = 0);
  void write(const sensors::LidarScan& s, core::TimeNs record_time = 0);
  void write(const sensors::CameraImage& s, core::TimeNs record_time = 0);
  void write(const sensors::SensorPacket& p);
  // Writes the index; idempotent. The destructor closes too, but swallows errors.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rmgs::bag
