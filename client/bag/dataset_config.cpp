#include "bag/dataset_config.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <string_view>

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(ws) - b + 1);
}

// Byte order mark that Windows editors put at the start of a UTF-8 text file.
constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

// "1305031102.175304": digits, one '.', digits (a TUM-style stamp in seconds).
bool looks_like_seconds(const std::string& s) {
  const auto dot = s.find('.');
  const auto digits = [&](std::size_t b, std::size_t e) {
    return e > b &&
           std::all_of(s.begin() + b, s.begin() + e, [](char c) { return c >= '0' && c <= '9'; });
  };
  return dot != std::string::npos && digits(0, dot) && digits(dot + 1, s.size());
}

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
    c.lidar_type =
        n->get_choice("type", "auto", {"auto", kCustomMsgType, kCustomMsg2Type, kPointCloud2Type});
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
  if (auto n = root.optional_child("evaluation")) {
    c.held_out_stamps_path = n->get_or<std::string>("held_out_stamps", "");
    c.held_out_every = n->get_in_range<int>("held_out_every", 0, 0, 100000);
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
  const core::ConfigNode root = core::ConfigNode::load_file(path);
  DatasetConfig c = parse_dataset_config(root);
  if (!c.held_out_stamps_path.empty()) {
    fs::path p(c.held_out_stamps_path);
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    c.held_out_stamps_path = fs::absolute(p).lexically_normal().string();
    try {
      c.held_out_stamps = load_held_out_stamps(c.held_out_stamps_path);
    } catch (const core::InputError& e) {
      root.child("evaluation").fail("held_out_stamps", e.what());
    }
  }
  return c;
}

std::vector<core::TimeNs> load_held_out_stamps(const std::string& path) {
  const std::string what = "held-out stamps file " + path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw core::InputError(what + ": is a directory");
  std::ifstream in(path);
  if (!in) throw core::InputError(what + ": cannot be opened");
  std::vector<core::TimeNs> stamps;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (number == 1 && line.rfind(kUtf8Bom, 0) == 0) line.erase(0, kUtf8Bom.size());
    const std::string text = trim(line.substr(0, line.find('#')));
    if (text.empty()) continue;
    core::TimeNs v = 0;
    const char* end = text.data() + text.size();
    const auto r = std::from_chars(text.data(), end, v);
    if (r.ec != std::errc() || r.ptr != end || v < 0)
      throw core::InputError(what + " line " + std::to_string(number) + ": '" + text +
                             "' is not an image stamp (a non-negative integer, ns)" +
                             (looks_like_seconds(text) ? "; it looks like seconds" : ""));
    stamps.push_back(v);
  }
  if (in.bad()) throw core::InputError(what + ": read error");
  std::sort(stamps.begin(), stamps.end());
  stamps.erase(std::unique(stamps.begin(), stamps.end()), stamps.end());
  return stamps;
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
  if (!c.held_out_stamps_path.empty() || c.held_out_every != 0) {
    e << YAML::Key << "evaluation" << YAML::Value << YAML::BeginMap;
    if (!c.held_out_stamps_path.empty())
      e << YAML::Key << "held_out_stamps" << YAML::Value << c.held_out_stamps_path;
    if (c.held_out_every != 0)
      e << YAML::Key << "held_out_every" << YAML::Value << c.held_out_every;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace rmgs::bag
