// rmgs-sim: generates a synthetic LiDAR-IMU-camera dataset with ground truth (client/sim).
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/progress_bar.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/presets.hpp"

namespace {

using rmgs::sim::make_preset;
using rmgs::sim::preset_names;

void print_presets(std::ostream& os) {
  for (const auto& name : preset_names()) {
    const auto p = make_preset(name);
    char line[256];
    std::snprintf(line, sizeof line, "  %-12s %s\n", name.c_str(), p.description.c_str());
    os << line;
  }
}

void usage(std::ostream& os) {
  os << "Usage: rmgs-sim --preset NAME --out DIR [options]\n"
        "Generates a synthetic Livox Avia + IMU + camera dataset with ground truth:\n"
        "  DIR/<preset>.bag   ROS1 bag (/livox/lidar CustomMsg 10 Hz, /livox/imu 200 Hz in g,\n"
        "                     /left_camera/image/compressed JPEG 10 Hz)\n"
        "  DIR/groundtruth.tum, sensors.yaml, dataset.yaml, held_out.txt, manifest.json\n"
        "\nOptions:\n"
        "  --preset NAME   one of the presets below (required)\n"
        "  --out DIR       output directory, created if missing (required)\n"
        "  --seed N        replace the preset's seed (scene layout and all noise)\n"
        "  --duration S    stream length in seconds (same motion; default: the preset's)\n"
        "  --no-noise      exact IMU and LiDAR ranges (for debugging)\n"
        "  --no-camera     no images\n"
        "  --list          list the presets and exit\n"
        "  --help          this text\n"
        "\nPresets:\n";
  print_presets(os);
  os << "\nThe same preset and seed give byte-identical files.\n";
}

[[noreturn]] void fail(const std::string& msg) {
  std::cerr << "rmgs-sim: " << msg << "\n(see rmgs-sim --help)\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset_name, out;
  rmgs::sim::GeneratorOptions opts;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail("option " + a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--help" || a == "-h") {
        usage(std::cout);
        return 0;
      } else if (a == "--list") {
        print_presets(std::cout);
        return 0;
      } else if (a == "--preset") {
        preset_name = value();
      } else if (a == "--out") {
        out = value();
      } else if (a == "--seed") {
        const std::string v = value();
        std::size_t used = 0;
        opts.seed = std::stoull(v, &used);
        if (used != v.size() || v[0] == '-') throw std::invalid_argument(v);
      } else if (a == "--duration") {
        const std::string v = value();
        std::size_t used = 0;
        opts.duration_s = std::stod(v, &used);
        if (used != v.size() || !(*opts.duration_s > 0)) throw std::invalid_argument(v);
      } else if (a == "--no-noise") {
        opts.noise = false;
      } else if (a == "--no-camera") {
        opts.camera = false;
      } else {
        fail("unknown option " + a);
      }
    } catch (const std::logic_error&) {
      fail("bad value for " + a);
    }
  }
  if (preset_name.empty()) fail("--preset is required");
  if (out.empty()) fail("--out is required");

  rmgs::core::init_logging("info");
  try {
    const rmgs::sim::SimPreset preset = make_preset(preset_name);
    opts.out_dir = out;
    std::optional<rmgs::core::ProgressBar> bar;
    opts.progress = [&](std::uint64_t done, std::uint64_t total) {
      if (!bar) bar.emplace("rmgs-sim " + preset_name, total);
      if (done < total) bar->update(done);  // finish() draws the last step
    };
    const rmgs::sim::GeneratorSummary s = rmgs::sim::generate_dataset(preset, opts);
    if (bar) bar->finish();
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "preset        %s (seed %llu)\n"
                  "duration      %.2f s of sensor data\n"
                  "path length   %.1f m\n"
                  "messages      %llu IMU, %llu LiDAR (%llu returns), %llu images "
                  "(%llu held out)\n"
                  "bag           %s (%.1f MB)\n"
                  "wall time     %.1f s (scene %.1f s), %.2fx real time\n",
                  s.preset.c_str(), static_cast<unsigned long long>(s.seed), s.duration_s,
                  s.path_length_m, static_cast<unsigned long long>(s.imu_messages),
                  static_cast<unsigned long long>(s.lidar_messages),
                  static_cast<unsigned long long>(s.lidar_points),
                  static_cast<unsigned long long>(s.image_messages),
                  static_cast<unsigned long long>(s.held_out_images), s.bag_path.c_str(),
                  s.bag_bytes / 1e6, s.wall_s, s.scene_wall_s,
                  s.wall_s > 0 ? s.duration_s / s.wall_s : 0.0);
    std::cout << buf;
  } catch (const rmgs::core::InputError& e) {
    std::cerr << "rmgs-sim: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rmgs-sim: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
