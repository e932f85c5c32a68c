// Which topics of a ROS1 bag carry which sensor (config/datasets/*.yaml).
//
// YAML schema (each section optional; an absent section or an empty topic means the sensor
// is not in the bag; at least one topic is required; unknown keys are errors):
//   name: text
//   reorder_window_s: 0.2   (seconds of bag time packets are held to sort them by stamp)
//   lidar:  {topic: /livox/lidar, type: auto|livox_ros_driver/CustomMsg|sensor_msgs/PointCloud2,
//            time_field: auto|<field name>, time_unit: auto|s|ms|us|ns}
//   imu:    {topic: /livox/imu, type: auto|sensor_msgs/Imu, accel_unit: auto|mps2|g}
//   camera: {topic: /cam, type: auto|sensor_msgs/Image|sensor_msgs/CompressedImage}
// `type: auto` accepts any supported type; a named type is checked against the bag.
#pragma once

#include <string>

#include "core/config_node.hpp"
#include "sensors/types.hpp"

namespace rmgs::bag {

struct DatasetConfig {
  std::string name;
  std::string lidar_topic;   // livox_ros_driver/CustomMsg or sensor_msgs/PointCloud2
  std::string imu_topic;     // sensor_msgs/Imu
  std::string camera_topic;  // sensor_msgs/Image or sensor_msgs/CompressedImage; may be empty
  // The unit of sensor_msgs/Imu linear_acceleration in this dataset (Livox: g).
  sensors::AccelUnit imu_accel_unit = sensors::AccelUnit::kUnknown;
  // PointCloud2 only: the per-point time field ("auto": the first of t, time, timestamp,
  // offset_time present) and its unit.
  std::string pointcloud_time_field = "auto";
  std::string pointcloud_time_unit = "auto";  // auto | s | ms | us | ns
  // Expected ROS message types ("auto": any type supported for that sensor). The reader
  // rejects a bag whose topic has another type; the writer rejects a packet that it would
  // write as another type (e.g. a raw image to a CompressedImage topic).
  std::string lidar_type = "auto";
  std::string imu_type = "auto";
  std::string camera_type = "auto";
  // The reader sorts packets by stamp within this much bag (record) time. A recorder writes
  // a Livox scan when it ends, ~100 ms after its start stamp; 0.2 s covers that with margin.
  double reorder_window_s = 0.2;
};

// ROS type names.
inline constexpr const char* kCustomMsgType = "livox_ros_driver/CustomMsg";
inline constexpr const char* kPointCloud2Type = "sensor_msgs/PointCloud2";
inline constexpr const char* kImuType = "sensor_msgs/Imu";
inline constexpr const char* kImageType = "sensor_msgs/Image";
inline constexpr const char* kCompressedImageType = "sensor_msgs/CompressedImage";

// Throws core::ConfigError naming the key and file.
DatasetConfig load_dataset_config(const std::string& path);
DatasetConfig parse_dataset_config(const core::ConfigNode& root);
// YAML text that load_dataset_config reads back to the same values.
std::string dataset_config_to_yaml(const DatasetConfig& c);

}  // namespace rmgs::bag
