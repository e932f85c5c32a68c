// Named simulation presets: the road loop, the motion, the sensor rig and the seed of each
// dataset. A preset fully determines the generated files (same preset + seed → same bytes).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/se3.hpp"
#include "sensors/types.hpp"
#include "sim/camera_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/lidar_model.hpp"
#include "sim/scene.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

struct SimPreset {
  std::string name;
  std::string description;
  double duration_s = 30;              // sensor stream length (the trajectory's nominal duration)
  std::uint64_t seed = 1;              // drives the scene layout and every noise source
  sensors::TimeNs start_stamp_ns = 0;  // time of the first IMU sample (ns since epoch)

  TrajectoryParams trajectory;  // waypoints = the road loop
  CampusLayout layout;          // road_centerline is filled from the trajectory's curve
  double road_sample_spacing_m = 1.0;
  // Corridors in the waypoints' frame (TrajectoryParams::waypoints); preset_layout moves
  // them with the trajectory's curve into the scene frame.
  std::vector<CorridorSpec> corridors;

  ImuParams imu;
  LidarParams lidar;
  CameraParams camera;
  core::SE3 T_imu_lidar;
  core::SE3 T_imu_camera;
};

// In order: small_loop, campus_loop, long_drive, corridor, facades, handheld, drive_fast
// (the new ones last, so loops over the first five are unchanged).
std::vector<std::string> preset_names();
// Throws core::InputError naming the valid presets when `name` is unknown.
SimPreset make_preset(const std::string& name);

// The scene layout of a preset driven along `trajectory` (built from preset.trajectory):
// the road is the trajectory's curve, the corridors are moved with it.
CampusLayout preset_layout(const SimPreset& preset, const Trajectory& trajectory);

// The intervals [enter, leave] (seconds from the stream start, sampled every 10 ms) in which
// the IMU is inside `corridor` (scene frame) within the first `duration_s` seconds.
std::vector<std::pair<double, double>> corridor_passages(const CorridorSpec& corridor,
                                                         const Trajectory& trajectory,
                                                         double duration_s);

// The Avia + camera rig of FAST-LIVO2's handheld device (shared by all presets).
void apply_avia_rig(SimPreset& p);

}  // namespace rmgs::sim
