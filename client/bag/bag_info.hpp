// A summary of a ROS1 bag's contents from its index (like `rosbag info`), for rmgs-bag info.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/time.hpp"

namespace rmgs::bag {

struct TopicInfo {
  std::string topic;
  std::string type;
  std::string md5;
  std::size_t messages = 0;
  core::TimeNs first = 0, last = 0;  // bag (record) times, ns
  double rate_hz = 0;                // (messages - 1) / (last - first); 0 with < 2 messages
};

struct BagInfo {
  std::string path;
  std::uint64_t size_bytes = 0;
  std::uint32_t version = 0;  // 200 for ROS1 bag format 2.0
  core::TimeNs start = 0, end = 0;
  std::size_t messages = 0;
  std::vector<TopicInfo> topics;  // sorted by name
};

// Throws core::InputError like BagReader (missing, truncated or corrupt file).
BagInfo read_bag_info(const std::string& path);
// Human-readable text, one field or topic per line.
std::string format_bag_info(const BagInfo& info);

}  // namespace rmgs::bag
