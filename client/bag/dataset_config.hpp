// Which topics of a ROS1 bag carry which sensor (config/datasets/*.yaml).
//
// YAML schema (each section optional; an absent section or an empty topic means the sensor
// is not in the bag; at least one topic is required; unknown keys are errors):
//   name: text
//   reorder_window_s: 0.2   (seconds of bag time packets are held to sort them by stamp)
//   lidar:  {topic: /livox/lidar, type: auto|livox_ros_driver/CustomMsg|
//            livox_ros_driver2/CustomMsg|sensor_msgs/PointCloud2,
//            time_field: auto|<field name>, time_unit: auto|s|ms|us|ns}
//   imu:    {topic: /livox/imu, type: auto|sensor_msgs/Imu, accel_unit: auto|mps2|g}
//   camera: {topic: /cam, type: auto|sensor_msgs/Image|sensor_msgs/CompressedImage}
//   evaluation:                    (held-out images: evaluation views, never trained on)
//     held_out_stamps: held_out.txt  (image stamps in ns, one per line; '#' comments and blank
//                                    lines allowed; relative to the dataset YAML's folder)
//     held_out_every: 0              (image i, 0-based in stream order, is held out when
//                                    (i + 1) % N == 0; 0 = off; range [0, 100000])
// `type: auto` accepts any supported type; a named type is checked against the bag.
// Both evaluation rules may be given: the union is held out (bag::BagReader marks them).
#pragma once

#include <string>
#include <vector>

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
  // Held-out (evaluation) images; the reader sets CameraImage::held_out on them.
  // The stamps file as configured: load_dataset_config resolves a relative path against
  // the YAML's folder; parse_dataset_config (no file) keeps it as given. Empty: none.
  std::string held_out_stamps_path;
  // Image i (0-based, in the order the reader yields images) is held out when
  // (i + 1) % held_out_every == 0; 0 = off.
  int held_out_every = 0;
  // The stamps (ns) read from held_out_stamps_path, sorted and unique. Filled by
  // load_dataset_config, not by parse_dataset_config; an image whose stamp is exactly one
  // of them is held out.
  std::vector<core::TimeNs> held_out_stamps;
};

// ROS type names.
inline constexpr const char* kCustomMsgType = "livox_ros_driver/CustomMsg";
// Livox ROS Driver 2's name for the same message (same definition, same MD5).
inline constexpr const char* kCustomMsg2Type = "livox_ros_driver2/CustomMsg";
inline constexpr const char* kPointCloud2Type = "sensor_msgs/PointCloud2";
inline constexpr const char* kImuType = "sensor_msgs/Imu";
inline constexpr const char* kImageType = "sensor_msgs/Image";
inline constexpr const char* kCompressedImageType = "sensor_msgs/CompressedImage";

// Throws core::ConfigError naming the key and file. Also resolves and loads the held-out
// stamps file (a missing or malformed one is a ConfigError naming evaluation.held_out_stamps).
DatasetConfig load_dataset_config(const std::string& path);
// Parses only: held_out_stamps_path stays as given and held_out_stamps stays empty.
DatasetConfig parse_dataset_config(const core::ConfigNode& root);
// Reads a held-out stamps file: one integer stamp (ns, >= 0) per line; blank lines and
// '#' comments (whole-line or trailing) are skipped. Returns the stamps sorted and unique.
// Throws core::InputError naming the file (and the line) when it cannot be read or a line
// is not an integer stamp.
std::vector<core::TimeNs> load_held_out_stamps(const std::string& path);
// YAML text that load_dataset_config reads back to the same values.
std::string dataset_config_to_yaml(const DatasetConfig& c);

}  // namespace rmgs::bag
