// rmgs-sim: generates a synthetic LiDAR-IMU-camera dataset with ground truth (client/sim).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/command_line.hpp"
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
        "  DIR/<preset>.bag   ROS1 bag (/livox/lidar CustomMsg 10 Hz, /livox/imu 200 Hz in g*,\n"
        "                     /left_camera/image/compressed JPEG 10 Hz)\n"
        "  DIR/groundtruth.tum, sensors.yaml, dataset.yaml, held_out.txt, manifest.json\n"
        "  (* or m/s^2 with --accel-unit mps2)\n"
        "\nOptions:\n"
        "  --preset NAME   one of the presets below (required)\n"
        "  --out DIR       output directory, created if missing (required)\n"
        "  --seed N        replace the preset's seed (scene layout and all noise)\n"
        "  --duration S    stream length in seconds (same motion; default: the preset's)\n"
        "  --no-noise      exact IMU and LiDAR ranges (for debugging)\n"
        "  --no-camera     no images\n"
        "  --accel-unit U  IMU accelerations in the bag: g (default, as a Livox IMU) or mps2\n"
        "  --lidar-dropout F\n"
        "                  leave out a fraction F in [0, 1] of the LiDAR scans (seeded)\n"
        "  --camera-blackout START:DURATION\n"
        "                  no images from START for DURATION seconds (from the stream start)\n"
        "  --realism PROFILE\n"
        "                  the rig's and the world's real errors: ideal (default: the files\n"
        "                  are byte-identical to a run without it), typical, harsh\n"
        "  --realism-set KEY=VALUE\n"
        "                  change one option of the profile (repeatable; --list-realism)\n"
        "  --realism-only EFFECT[,EFFECT...]\n"
        "                  keep only these effects of the profile, the rest ideal\n"
        "  --list-realism  list the realism options with their typical and harsh values\n"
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

// A finite decimal number, the whole string; fails with `what` otherwise.
double parse_number(const std::string& v, const std::string& what) {
  const std::optional<double> x = rmgs::core::parse_decimal(v);
  if (!x) fail(what + ": '" + v + "' is not a number");
  return *x;
}

rmgs::sensors::AccelUnit parse_accel_unit(const std::string& v) {
  if (v == "g") return rmgs::sensors::AccelUnit::kG;
  if (v == "mps2") return rmgs::sensors::AccelUnit::kMetersPerSecond2;
  fail("--accel-unit must be g or mps2, got '" + v + "'");
}

double parse_dropout(const std::string& v) {
  const double f = parse_number(v, "--lidar-dropout");
  if (f < 0 || f > 1) fail("--lidar-dropout must be a fraction in [0, 1], got " + v);
  return f;
}

rmgs::sim::CameraBlackout parse_blackout(const std::string& v) {
  const std::size_t colon = v.find(':');
  if (colon == std::string::npos)
    fail("--camera-blackout needs START:DURATION in seconds (e.g. 10:2), got '" + v + "'");
  rmgs::sim::CameraBlackout b;
  b.start_s = parse_number(v.substr(0, colon), "--camera-blackout START");
  b.duration_s = parse_number(v.substr(colon + 1), "--camera-blackout DURATION");
  if (b.start_s < 0) fail("--camera-blackout START must be >= 0 s, got '" + v + "'");
  if (!(b.duration_s > 0)) fail("--camera-blackout DURATION must be > 0 s, got '" + v + "'");
  return b;
}

void print_realism(std::ostream& os) {
  auto typical = rmgs::sim::realism_profile("typical");
  auto harsh = rmgs::sim::realism_profile("harsh");
  char line[320];
  std::snprintf(line, sizeof line, "  %-38s %-9s %9s %9s  %-24s %s\n", "option", "unit", "typical",
                "harsh", "effect", "what");
  os << line;
  for (const auto& k : rmgs::sim::realism_keys()) {
    std::snprintf(line, sizeof line, "  %-38s %-9s %9g %9g  %-24s %s\n", k.name.c_str(),
                  k.unit.c_str(), k.field(typical), k.field(harsh), k.effect.c_str(),
                  k.what.c_str());
    os << line;
  }
}

// KEY=VALUE of --realism-set, applied once the profile is known.
std::pair<std::string, double> parse_realism_set(const std::string& v) {
  const std::size_t eq = v.find('=');
  if (eq == std::string::npos || eq == 0)
    fail("--realism-set needs KEY=VALUE (e.g. camera.exposure_time_ms=8), got '" + v + "'");
  return {v.substr(0, eq), parse_number(v.substr(eq + 1), "--realism-set " + v.substr(0, eq))};
}

std::vector<std::string> comma_list(const std::string& v) {
  std::vector<std::string> items;
  std::size_t start = 0;
  while (start <= v.size()) {
    const std::size_t comma = std::min(v.find(',', start), v.size());
    if (comma > start) items.push_back(v.substr(start, comma - start));
    start = comma + 1;
  }
  return items;
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset_name, out, realism = "ideal";
  std::vector<std::pair<std::string, double>> realism_sets;
  std::vector<std::string> realism_only;
  rmgs::sim::GeneratorOptions opts;
  rmgs::core::CommandLine cl(argc, argv, "rmgs-sim");
  while (cl.next()) {
    const std::string a = cl.arg();
    const auto value = [&cl] { return cl.value(); };
    try {
      if (a == "--help" || a == "-h") {
        usage(std::cout);
        return 0;
      } else if (a == "--list-realism") {
        print_realism(std::cout);
        return 0;
      } else if (a == "--realism") {
        realism = value();
      } else if (a == "--realism-set") {
        realism_sets.push_back(parse_realism_set(value()));
      } else if (a == "--realism-only") {
        realism_only = comma_list(value());
        if (realism_only.empty()) fail("--realism-only needs at least one effect");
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
      } else if (a == "--accel-unit") {
        opts.accel_unit = parse_accel_unit(value());
      } else if (a == "--lidar-dropout") {
        opts.lidar_dropout = parse_dropout(value());
      } else if (a == "--camera-blackout") {
        opts.camera_blackout = parse_blackout(value());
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
    opts.realism = rmgs::sim::realism_profile(realism);
    if (!realism_only.empty()) opts.realism = rmgs::sim::only_effects(opts.realism, realism_only);
    for (const auto& [key, v] : realism_sets)
      rmgs::sim::set_realism_key(opts.realism, key, v);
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
    if (opts.accel_unit || opts.lidar_dropout > 0 || opts.camera_blackout) {
      const bool in_g = rmgs::sim::apply_overrides(preset, opts).imu.report_in_g;
      std::snprintf(buf, sizeof buf,
                    "robustness    IMU in %s, %llu LiDAR scans dropped, %llu images blacked out\n",
                    in_g ? "g" : "m/s^2", static_cast<unsigned long long>(s.lidar_scans_dropped),
                    static_cast<unsigned long long>(s.images_blacked_out));
      std::cout << buf;
    }
  } catch (const rmgs::core::InputError& e) {
    std::cerr << "rmgs-sim: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rmgs-sim: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
