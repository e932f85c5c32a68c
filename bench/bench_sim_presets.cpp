// Generates each simulator preset into a temporary directory and prints a markdown table of
// what it produced and how fast. Usage: rmgs-bench-sim-presets [--presets a,b] [--keep]
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/presets.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::vector<std::string> presets = rmgs::sim::preset_names();
  bool keep = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--presets" && i + 1 < argc) {
      presets.clear();
      std::stringstream ss(argv[++i]);
      for (std::string p; std::getline(ss, p, ',');)
        if (!p.empty()) presets.push_back(p);
    } else if (a == "--keep") {
      keep = true;
    } else {
      std::cerr << "usage: rmgs-bench-sim-presets [--presets a,b] [--keep]\n"
                   "  --keep  leave the generated datasets in the temp directory\n";
      return a == "--help" ? 0 : 2;
    }
  }
  const fs::path root = fs::temp_directory_path() / "rmgs-bench-sim-presets";
  std::vector<std::string> rows;
  for (const auto& name : presets) {
    try {
      const rmgs::sim::SimPreset preset = rmgs::sim::make_preset(name);
      rmgs::sim::GeneratorOptions o;
      o.out_dir = (root / name).string();
      fs::remove_all(o.out_dir);
      std::cerr << "generating " << name << " ...\n";
      const auto s = rmgs::sim::generate_dataset(preset, o);
      char row[512];
      std::snprintf(row, sizeof row,
                    "| %s | %.1f | %.1f | %llu | %llu | %llu | %.1f | %.1f | %.2f |", name.c_str(),
                    s.duration_s, s.path_length_m, static_cast<unsigned long long>(s.imu_messages),
                    static_cast<unsigned long long>(s.lidar_messages),
                    static_cast<unsigned long long>(s.image_messages), s.bag_bytes / 1e6, s.wall_s,
                    s.wall_s > 0 ? s.duration_s / s.wall_s : 0.0);
      rows.push_back(row);
      if (!keep) fs::remove_all(o.out_dir);
    } catch (const std::exception& e) {
      std::cerr << "rmgs-bench-sim-presets: " << name << ": " << e.what() << "\n";
      return 1;
    }
  }
  std::cout << "| preset | sensor duration s | path m | IMU msgs | LiDAR msgs | images | bag MB "
               "| wall s | × real time |\n"
               "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows)
    std::cout << r << "\n";
  return 0;
}
