// rmgs-bag: inspect ROS1 bags (topics, types, counts, rates, time range) and check them
// against a dataset config (config/datasets/*.yaml); convert an RGB-D frame folder into a
// bag with its dataset/sensor configs and ground-truth poses.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "bag/bag_info.hpp"
#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "bag/rgbd_conversion.hpp"
#include "core/error.hpp"

namespace {

constexpr const char* kUsage =
    "usage: rmgs-bag info BAG [--dataset D.yaml [--check]]\n"
    "       rmgs-bag from-rgbd DIR --out-dir OUT [--rate HZ] [--start-ns N] [--depth-scale S]\n"
    "                [--stride K] [--max-depth M] [--held-out I,J,...] [--intrinsics K.txt]\n"
    "\n"
    "info:\n"
    "Prints the topics of a ROS1 bag with their types, MD5 sums, message counts and average\n"
    "rates, and the bag's time range and duration (bag record times).\n"
    "\n"
    "  --dataset D.yaml  also check the bag against a dataset config: every configured topic\n"
    "                    must be present with a supported type and matching MD5 sum\n"
    "  --check           with --dataset: decode every selected message and report the\n"
    "                    header-stamp range per sensor\n"
    "\n"
    "from-rgbd: converts an RGB-D frame folder (frame-NNNNNN.color.png 8-bit RGB,\n"
    "frame-NNNNNN.depth.png 16-bit, frame-NNNNNN.pose.txt 4x4 camera-to-world; K in\n"
    "camera-intrinsics.txt beside the frames or one folder up; DIR may be a dataset root\n"
    "with one seq-*/ folder) into OUT/rgbd.bag (/rgbd/points: sensor_msgs/PointCloud2, the\n"
    "depth back-projected into the camera frame; /rgbd/image: sensor_msgs/Image rgb8; no\n"
    "IMU), OUT/dataset.yaml, OUT/sensors.yaml (K; identity extrinsics), OUT/groundtruth.tum\n"
    "(T_world_imu = camera-to-world) and OUT/held_out.txt (held-out stamps, ns). Frame i of\n"
    "the sorted frames is stamped START + i / RATE.\n"
    "  --out-dir OUT       output folder (created)\n"
    "  --rate HZ           frame rate of the stamps (default 10)\n"
    "  --start-ns N        stamp of the first frame, ns (default 1700000000000000000)\n"
    "  --depth-scale S     depth units per metre (default 1000: millimetres)\n"
    "  --stride K          back-project every K-th pixel in x and y (default 1: all)\n"
    "  --max-depth M       drop points farther than M metres (default 0: no limit)\n"
    "  --held-out I,J      frame numbers (NNNNNN) held out for evaluation (default none)\n"
    "  --intrinsics FILE   the 3x3 K file, if not camera-intrinsics.txt as above\n"
    "\n"
    "  -h, --help          this text\n"
    "\n"
    "Exit status: 0 success, 1 unreadable input or failed check, 2 bad usage.\n";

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

// Parses a whole-string number; false on trailing characters or range errors.
bool parse_double(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0';
}

bool parse_int64(const char* text, long long& out) {
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(text, &end, 10);
  return end != text && *end == '\0' && errno == 0;
}

bool parse_index_list(const std::string& text, std::vector<int>& out) {
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = text.find(',', pos);
    const std::string item = text.substr(pos, comma == std::string::npos ? comma : comma - pos);
    long long v = 0;
    if (!parse_int64(item.c_str(), v) || v < 0 || v > 999999999) return false;
    out.push_back(static_cast<int>(v));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return !out.empty();
}

int usage_error(const std::string& what) {
  std::fprintf(stderr, "rmgs-bag: %s\n%s", what.c_str(), kUsage);
  return 2;
}

int from_rgbd(int argc, char** argv) {
  rmgs::bag::RgbdConversionOptions o;
  std::string dir, out_dir;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    double d = 0;
    long long n = 0;
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--out-dir" && has_value) {
      out_dir = argv[++i];
    } else if (a == "--intrinsics" && has_value) {
      o.intrinsics_path = argv[++i];
    } else if (a == "--rate" && has_value) {
      if (!parse_double(argv[++i], o.rate_hz)) return usage_error("--rate: not a number");
    } else if (a == "--start-ns" && has_value) {
      if (!parse_int64(argv[++i], n)) return usage_error("--start-ns: not an integer");
      o.start_ns = n;
    } else if (a == "--depth-scale" && has_value) {
      if (!parse_double(argv[++i], o.depth_scale))
        return usage_error("--depth-scale: not a number");
    } else if (a == "--stride" && has_value) {
      if (!parse_int64(argv[++i], n) || n < 1 || n > 100000)
        return usage_error("--stride: not an integer >= 1");
      o.stride = static_cast<int>(n);
    } else if (a == "--max-depth" && has_value) {
      if (!parse_double(argv[++i], d)) return usage_error("--max-depth: not a number");
      o.max_depth_m = d;
    } else if (a == "--held-out" && has_value) {
      if (!parse_index_list(argv[++i], o.held_out))
        return usage_error("--held-out: expected frame numbers like 1,3");
    } else if (!a.empty() && a[0] == '-') {
      return usage_error("unknown or incomplete option '" + a + "'");
    } else if (dir.empty()) {
      dir = a;
    } else {
      return usage_error("unexpected argument '" + a + "'");
    }
  }
  if (dir.empty() || out_dir.empty()) return usage_error("from-rgbd needs DIR and --out-dir");
  try {
    const auto r = rmgs::bag::convert_rgbd_folder(dir, out_dir, o);
    std::printf("frames   %zu from %s (%ux%u, K from %s)\n", r.stamps.size(), r.frames_dir.c_str(),
                r.width, r.height, r.intrinsics_path.c_str());
    std::printf("points   %zu (%.0f per frame, camera frame)\n", r.total_points(),
                static_cast<double>(r.total_points()) / static_cast<double>(r.stamps.size()));
    const auto secs = [](long long ns) {
      char buf[48];
      std::snprintf(buf, sizeof buf, "%lld.%09lld", ns / 1000000000LL, ns % 1000000000LL);
      return std::string(buf);
    };
    std::printf("stamps   %s .. %s s (%g Hz)\n", secs(r.stamps.front()).c_str(),
                secs(r.stamps.back()).c_str(), o.rate_hz);
    std::printf("held out %zu frame(s)\n", r.held_out_stamps.size());
    std::printf("wrote    %s (%s, %s)\n", r.bag_path.c_str(), o.points_topic.c_str(),
                o.image_topic.c_str());
    for (const auto* f : {&r.dataset_path, &r.sensors_path, &r.groundtruth_path, &r.held_out_path})
      std::printf("         %s\n", f->c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bag: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "from-rgbd") == 0) return from_rgbd(argc, argv);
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
