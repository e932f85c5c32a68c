// Reads a ROS1 bag into time-ordered sensor packets (client/bag, DESIGN.md §3).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "bag/dataset_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::bag {

// Packets come in stamp order: each packet's stamp is its message header stamp (CustomMsg:
// timebase, or the header stamp when timebase is 0), and since a recorder writes messages
// when they arrive (a Livox scan ~100 ms after its start stamp), the reader holds packets
// for DatasetConfig::reorder_window_s of bag record time and releases them sorted by stamp
// (ties keep record order). A message later than the window is released as it comes; the
// consumer's per-stream order check then rejects it if it goes back in time.
// Units: IMU acceleration in the dataset's accel unit (ImuSample::unit), gyro rad/s;
// LiDAR points in metres, LiDAR frame; images as stored (compressed bytes or packed pixels).
// Supported types: livox_ros_driver/CustomMsg (also as livox_ros_driver2/CustomMsg, Livox
// ROS Driver 2's name for it) and sensor_msgs/PointCloud2 (time field rules
// in bag/pointcloud2_decoding.hpp), sensor_msgs/Imu, sensor_msgs/Image (rgb8, bgr8, mono8),
// sensor_msgs/CompressedImage (jpeg, png).
//
// Held-out (evaluation) images: an image is yielded with CameraImage::held_out set when its
// stamp is exactly one of DatasetConfig::held_out_stamps, or when it is the i-th image the
// reader yields (0-based) and (i + 1) % DatasetConfig::held_out_every == 0. If held-out
// stamps were given but none matched an image, the end of the stream logs a warning.
//
// Opens `path` and selects the dataset's topics (empty topics are skipped). Throws core::InputError
// with a clear reason for: a missing file, a truncated or corrupt bag, a configured topic absent
// from the bag, a topic of an unsupported type, an MD5 sum that does not match the type.
class BagReader {
 public:
  BagReader(const std::string& path, const DatasetConfig& dataset);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  // The next packet in stamp order; nullopt at the end. Throws core::InputError on a
  // message that cannot be decoded (the reason names topic and message index); the reader
  // is then past that message and the next call goes on with the following one.
  std::optional<sensors::SensorPacket> next();

  // Time range of the selected topics (ns), from the bag index: record (bag) times, which
  // may differ slightly from the header stamps the packets carry. 0 when empty.
  core::TimeNs start_stamp() const;
  core::TimeNs end_stamp() const;
  std::size_t message_count() const;  // selected topics only
  // Images yielded so far with held_out set (by either rule).
  std::size_t held_out_images() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rmgs::bag
