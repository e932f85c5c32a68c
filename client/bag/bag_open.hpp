// Opening a bag for reading with errors that say what is wrong with the file (internal to
// rmgs_bag: includes ROS).
#pragma once

#include <rosbag/bag.h>

#include <string>

namespace rmgs::bag::detail {

// Throws core::InputError: file missing or not a regular file, not a bag, unindexed
// (interrupted recording), truncated or corrupt.
void open_for_reading(rosbag::Bag& bag, const std::string& path);

// "bag <path>: " — the prefix of every reader message.
std::string bag_prefix(const std::string& path);

}  // namespace rmgs::bag::detail
