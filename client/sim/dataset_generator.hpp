// Generates one synthetic dataset directory from a preset:
//   <preset>.bag     ROS1 bag, FAST-LIVO2 topics (sim_dataset_config): IMU 200 Hz (in g or m/s²),
//                    LiDAR 10 Hz (livox_ros_driver/CustomMsg), camera 10 Hz (JPEG)
//   groundtruth.tum  IMU pose in the world frame at every IMU stamp
//                    (t tx ty tz qx qy qz qw; t in seconds since the epoch, ns digits)
//   sensors.yaml     the rig calibration (sensors::sensor_config_to_yaml)
//   dataset.yaml     the bag's topic configuration (bag::dataset_config_to_yaml), with
//                    evaluation: {held_out_stamps: held_out.txt}
//   held_out.txt     stamps (ns) of held-out evaluation images, one per line (the bag reader
//                    marks these images CameraImage::held_out)
//   manifest.json    every parameter, the seed, counts, duration, path length, versions
//   movers.csv, mover_tracks.csv  with movers only (realism movers.*; mover_records.hpp)
// Same preset and seed → byte-identical files (no wall-clock values are written).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "bag/bag_writer.hpp"
#include "bag/dataset_config.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/presets.hpp"
#include "sim/realism.hpp"

namespace rmgs::sim {

inline constexpr const char* kGeneratorVersion = "rmgs-sim 1.0";

// Images with stamps in [start_s, start_s + duration_s) (seconds from the stream start)
// are not written.
struct CameraBlackout {
  double start_s = 0;
  double duration_s = 0;
};

struct GeneratorOptions {
  std::string out_dir;
  std::optional<std::uint64_t> seed;  // replaces the preset's seed (scene and noise)
  std::optional<double> duration_s;   // shorter or longer stream, same motion and speed
  bool noise = true;                  // false: exact IMU, no range/bearing/intensity noise
  bool camera = true;                 // false: no images (sensors.yaml has_camera: false)
  bag::BagCompression compression = bag::BagCompression::kLz4;  // LZ4 is deterministic
  // Robustness variants; the defaults leave the files exactly as the preset gives them.
  // The bag's IMU acceleration unit: kG or kMetersPerSecond2 (default: the preset's, g).
  std::optional<sensors::AccelUnit> accel_unit;
  double lidar_dropout = 0;  // fraction in [0, 1] of LiDAR scans left out (seeded)
  std::optional<CameraBlackout> camera_blackout;
  // The real-world errors of the rig and the world (realism.hpp); ideal (the default) leaves
  // every file as the preset gives it.
  RealismProfile realism;
  // Called after each 100 ms frame with (frames done, frames total).
  std::function<void(std::uint64_t, std::uint64_t)> progress;
};

struct GeneratorSummary {
  std::string preset;
  std::uint64_t seed = 0;
  double duration_s = 0;     // sensor stream length
  double path_length_m = 0;  // ground-truth path length over the stream
  std::uint64_t imu_messages = 0, lidar_messages = 0, image_messages = 0;
  std::uint64_t lidar_scans_dropped = 0, images_blacked_out = 0;  // robustness options
  std::uint64_t held_out_images = 0;
  std::uint64_t lidar_points = 0, lidar_shots = 0;
  std::uint64_t lidar_mover_points = 0;  // of lidar_points, from movers (mover_records.hpp)
  std::uint64_t bag_bytes = 0;
  std::string bag_path;
  double wall_s = 0;        // total generation time (not written to any file)
  double scene_wall_s = 0;  // of which building the scene and the ray caster
};

// The dataset configuration of simulator bags (same as config/datasets/sim.yaml, whose
// IMU accelerations are in g).
bag::DatasetConfig sim_dataset_config(sensors::AccelUnit accel_unit = sensors::AccelUnit::kG);

// The rig calibration a generated dataset is described by.
sensors::SensorConfig make_sensor_config(const SimPreset& preset, bool camera);

// Applies the options' overrides (seed, duration, acceleration unit) to a preset. Throws
// core::InputError on invalid options (duration, dropout, blackout, unit).
SimPreset apply_overrides(SimPreset preset, const GeneratorOptions& options);

// Whether --lidar-dropout leaves out scan `index`: a seeded draw per scan, so a fraction
// `fraction` of the scans on average, the same ones for the same seed.
bool lidar_scan_dropped(std::uint64_t seed, std::int64_t index, double fraction);
// Whether an image at `t` seconds from the stream start falls in the blackout.
bool in_camera_blackout(const std::optional<CameraBlackout>& blackout, double t);

// Throws core::InputError when the directory cannot be created or written.
GeneratorSummary generate_dataset(const SimPreset& preset, const GeneratorOptions& options);

}  // namespace rmgs::sim
