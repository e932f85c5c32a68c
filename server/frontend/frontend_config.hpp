// Settings of the front-end (`frontend:` section of a config file), with FAST-LIVO2's Avia
// values as defaults where they are known (each sub-config documents its own sources).
#pragma once

#include "core/config_node.hpp"
#include "frontend/imu/imu_initializer.hpp"
#include "frontend/imu/imu_propagation.hpp"
#include "frontend/lidar/voxel_map_config.hpp"
#include "frontend/lio/lio_update.hpp"
#include "frontend/visual/visual_config.hpp"

namespace rmgs::frontend {

enum class FrontendMode {
  kLio,   // LiDAR-inertial: updates at scan ends, camera ignored
  kLivo,  // LiDAR-inertial-visual: updates at image times (FAST-LIVO2)
};

// "lio" / "livo"; throws core::ConfigError otherwise.
FrontendMode parse_frontend_mode(const std::string& s);
const char* to_string(FrontendMode m);

struct FrontendConfig {
  FrontendMode mode = FrontendMode::kLivo;
  ImuInitConfig imu_init;
  // IMU noise: the rig's densities unless overridden here (PropagationSettings).
  PropagationSettings propagation;
  VoxelMapConfig voxel_map;
  LioUpdateConfig lio;
  VisualConfig visual;
  // livo: with no image for this long after the last update, a LiDAR-only update runs at
  // the next scan start (a camera blackout degrades to LIO instead of stalling). Chosen:
  // 2.5 camera periods at 10 Hz.
  double camera_timeout_s = 0.25;
  // Divergence (chosen bounds, far beyond handheld or vehicle motion): a speed above
  // max_speed_mps or a position standard deviation above max_position_std_m resets the
  // state to the last good one.
  double max_speed_mps = 40.0;
  double max_position_std_m = 10.0;
  // Velocity innovation: after an accepted LiDAR update, the estimated velocity may differ
  // from the mean velocity since the last good state (their positions over the elapsed
  // time) by at most this (m/s; chosen: 10× the difference that 2 m/s² of acceleration
  // makes over 0.1 s). LiDAR does not observe velocity directly, so a corrupted IMU stretch
  // shows here first.
  double max_velocity_mismatch_mps = 2.0;
  // Added to the reset state's covariance (rad², m², (m/s)²; chosen: a 0.1 rad, 1 m, 1 m/s
  // search so the LiDAR update can re-associate after up to ~1 s of corrupted motion).
  double recovery_rot_var = 0.01;
  double recovery_pos_var = 1.0;
  double recovery_vel_var = 1.0;
  // A coloured point farther than this behind the depth image's nearest return at its pixel
  // is occluded and keeps no colour (m; chosen).
  double color_occlusion_m = 0.3;
};

// Reads a `frontend` section: mode, camera_timeout_s, max_speed_mps, max_position_std_m,
// max_velocity_mismatch_mps, recovery_rot_var, recovery_pos_var, recovery_vel_var,
// color_occlusion_m and the sub-sections imu_init, propagation, voxel_map, lio, visual.
FrontendConfig parse_frontend_config(const core::ConfigNode& section);

}  // namespace rmgs::frontend
