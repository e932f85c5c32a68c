// rmgs-bag: inspect ROS1 bags (topics, types, counts, rates, time range) and check them
// against a dataset config (config/datasets/*.yaml).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "bag/bag_info.hpp"
#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "core/error.hpp"

namespace {

constexpr const char* kUsage =
    "usage: rmgs-bag info BAG [--dataset D.yaml [--check]]\n"
    "\n"
    "Prints the topics of a ROS1 bag with their types, MD5 sums, message counts and average\n"
    "rates, and the bag's time range and duration (bag record times).\n"
    "\n"
    "  --dataset D.yaml  also check the bag against a dataset config: every configured topic\n"
    "                    must be present with a supported type and matching MD5 sum\n"
    "  --check           with --dataset: decode every selected message and report the\n"
    "                    header-stamp range per sensor\n"
    "  -h, --help        this text\n"
    "\n"
    "Exit status: 0 success, 1 unreadable bag or failed check, 2 bad usage.\n";

struct Range {
  std::size_t count = 0;
  rmgs::core::TimeNs first = 0, last = 0;
  void add(rmgs::core::TimeNs t) {
    if (count == 0 || t < first) first = t;
    if (count == 0 || t > last) last = t;
    ++count;
  }
};

void print_range(const char* name, const Range& r) {
  if (r.count == 0) return;
  std::printf("  %-7s %8zu packets  stamps %.6f .. %.6f\n", name, r.count, r.first * 1e-9,
              r.last * 1e-9);
}

int check_dataset(const std::string& bag_path, const std::string& dataset_path, bool decode) {
  const auto dataset = rmgs::bag::load_dataset_config(dataset_path);
  rmgs::bag::BagReader reader(bag_path, dataset);
  std::printf("dataset %s (%s): topics present with supported types and MD5 sums\n",
              dataset.name.c_str(), dataset_path.c_str());
  const auto line = [](const char* sensor, const std::string& topic) {
    if (!topic.empty()) std::printf("  %-7s %s\n", sensor, topic.c_str());
  };
  line("lidar", dataset.lidar_topic);
  line("imu", dataset.imu_topic);
  line("camera", dataset.camera_topic);
  std::printf("  selected messages: %zu\n", reader.message_count());
  if (!decode) return 0;
  Range ranges[3];
  std::size_t failures = 0;
  for (;;) {
    try {
      auto p = reader.next();
      if (!p) break;
      ranges[p->index()].add(rmgs::sensors::packet_stamp(*p));
    } catch (const rmgs::core::InputError& e) {
      if (failures++ < 10) std::fprintf(stderr, "rmgs-bag: %s\n", e.what());
    }
  }
  print_range("imu", ranges[0]);
  print_range("lidar", ranges[1]);
  print_range("camera", ranges[2]);
  if (failures > 0) {
    std::fprintf(stderr, "rmgs-bag: %zu message(s) could not be decoded\n", failures);
    return 1;
  }
  std::printf("  all messages decoded\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string command, bag_path, dataset_path;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--dataset" && i + 1 < argc) {
      dataset_path = argv[++i];
    } else if (a == "--check") {
      check = true;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "rmgs-bag: unknown or incomplete option '%s'\n%s", a.c_str(), kUsage);
      return 2;
    } else if (command.empty()) {
      command = a;
    } else if (bag_path.empty()) {
      bag_path = a;
    } else {
      std::fprintf(stderr, "rmgs-bag: unexpected argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (command != "info" || bag_path.empty() || (check && dataset_path.empty())) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  try {
    std::fputs(rmgs::bag::format_bag_info(rmgs::bag::read_bag_info(bag_path)).c_str(), stdout);
    if (!dataset_path.empty()) return check_dataset(bag_path, dataset_path, check);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bag: %s\n", e.what());
    return 1;
  }
}
