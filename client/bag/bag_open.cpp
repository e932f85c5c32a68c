#include "bag/bag_open.hpp"

#include <filesystem>
#include <system_error>

#include "core/error.hpp"

namespace rmgs::bag::detail {

std::string bag_prefix(const std::string& path) {
  return "bag " + path + ": ";
}

void open_for_reading(rosbag::Bag& bag, const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    throw core::InputError(bag_prefix(path) + "file not found");
  if (!std::filesystem::is_regular_file(status))
    throw core::InputError(bag_prefix(path) + "not a regular file");
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagUnindexedException&) {
    throw core::InputError(bag_prefix(path) +
                           "the bag has no index (was the recording interrupted?); "
                           "repair it with `rosbag reindex`");
  } catch (const std::exception& e) {
    // rosbag reports a cut file as a failed read or seek of the index at its end.
    throw core::InputError(bag_prefix(path) +
                           "cannot be read as a ROS1 bag (truncated or corrupt?): " + e.what());
  }
}

}  // namespace rmgs::bag::detail
