#include "bag/dataset_config.hpp"

namespace rmgs::bag {
namespace {

std::string parse_topic(const core::ConfigNode& n) {
  const auto topic = n.get<std::string>("topic");
  if (!topic.empty() && topic.front() != '/')
    n.fail("topic", "'" + topic + "' must be an absolute ROS name (start with '/')");
  return topic;
}

const char* accel_unit_name(sensors::AccelUnit u) {
  switch (u) {
    case sensors::AccelUnit::kG:
      return "g";
    case sensors::AccelUnit::kMetersPerSecond2:
      return "mps2";
    case sensors::AccelUnit::kUnknown:
      break;
  }
  return "auto";
}

}  // namespace

DatasetConfig parse_dataset_config(const core::ConfigNode& root) {
  DatasetConfig c;
  c.name = root.get_or<std::string>("name", "");
  c.reorder_window_s = root.get_in_range<double>("reorder_window_s", 0.2, 0.0, 10.0);
  if (auto n = root.optional_child("lidar")) {
    c.lidar_topic = parse_topic(*n);
    c.lidar_type = n->get_choice("type", "auto", {"auto", kCustomMsgType, kPointCloud2Type});
    c.pointcloud_time_field = n->get_or<std::string>("time_field", "auto");
    c.pointcloud_time_unit = n->get_choice("time_unit", "auto", {"auto", "s", "ms", "us", "ns"});
  }
  if (auto n = root.optional_child("imu")) {
    c.imu_topic = parse_topic(*n);
    c.imu_type = n->get_choice("type", "auto", {"auto", kImuType});
    const std::string u = n->get_choice("accel_unit", "auto", {"auto", "mps2", "g"});
    c.imu_accel_unit = u == "g"      ? sensors::AccelUnit::kG
                       : u == "mps2" ? sensors::AccelUnit::kMetersPerSecond2
                                     : sensors::AccelUnit::kUnknown;
  }
  if (auto n = root.optional_child("camera")) {
    c.camera_topic = parse_topic(*n);
    c.camera_type = n->get_choice("type", "auto", {"auto", kImageType, kCompressedImageType});
  }
  root.check_no_unknown_keys();
  if (c.lidar_topic.empty() && c.imu_topic.empty() && c.camera_topic.empty())
    throw core::ConfigError("config " + root.file() +
                            ": no topic given (set at least one of lidar.topic, imu.topic, "
                            "camera.topic)");
  const auto& a = c.lidar_topic;
  const auto& b = c.imu_topic;
  const auto& d = c.camera_topic;
  if ((!a.empty() && (a == b || a == d)) || (!b.empty() && b == d))
    throw core::ConfigError("config " + root.file() + ": two sensors share one topic");
  return c;
}

DatasetConfig load_dataset_config(const std::string& path) {
  return parse_dataset_config(core::ConfigNode::load_file(path));
}

std::string dataset_config_to_yaml(const DatasetConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << c.name;
  e << YAML::Key << "reorder_window_s" << YAML::Value << core::format_number(c.reorder_window_s);
  if (!c.lidar_topic.empty()) {
    e << YAML::Key << "lidar" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "topic" << YAML::Value << c.lidar_topic;
    e << YAML::Key << "type" << YAML::Value << c.lidar_type;
    e << YAML::Key << "time_field" << YAML::Value << c.pointcloud_time_field;
    e << YAML::Key << "time_unit" << YAML::Value << c.pointcloud_time_unit;
    e << YAML::EndMap;
  }
  if (!c.imu_topic.empty()) {
    e << YAML::Key << "imu" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "topic" << YAML::Value << c.imu_topic;
    e << YAML::Key << "type" << YAML::Value << c.imu_type;
    e << YAML::Key << "accel_unit" << YAML::Value << accel_unit_name(c.imu_accel_unit);
    e << YAML::EndMap;
  }
  if (!c.camera_topic.empty()) {
    e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "topic" << YAML::Value << c.camera_topic;
    e << YAML::Key << "type" << YAML::Value << c.camera_type;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace rmgs::bag
