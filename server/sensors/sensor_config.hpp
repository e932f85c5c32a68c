// The calibration of one sensor rig: camera intrinsics, extrinsics, IMU noise, time offsets.
// Loaded from YAML (config/sensors/*.yaml, or written by the simulator) and carried in
// CreateSession on the wire.
#pragma once

#include <array>
#include <string>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "core/time.hpp"
#include "sensors/types.hpp"

namespace rmgs::sensors {

// Pinhole camera with OpenCV plumb-bob distortion.
struct CameraIntrinsics {
  std::uint32_t width = 0, height = 0;    // pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  std::array<double, 5> distortion{};     // k1 k2 p1 p2 k3
};

// Continuous-time noise densities (Kalibr convention).
struct ImuNoise {
  double gyro_noise_density = 0;      // rad/s/√Hz
  double accel_noise_density = 0;     // m/s²/√Hz
  double gyro_bias_random_walk = 0;   // rad/s²/√Hz
  double accel_bias_random_walk = 0;  // m/s³/√Hz
  double rate_hz = 200;
};

struct SensorConfig {
  std::string name;
  bool has_camera = true;
  CameraIntrinsics camera;
  core::SE3 T_imu_lidar;
  core::SE3 T_imu_camera;
  ImuNoise imu_noise;
  AccelUnit accel_unit = AccelUnit::kUnknown;
  core::TimeNs lidar_time_offset_ns = 0;  // added to LiDAR stamps to reach the IMU clock
  core::TimeNs camera_time_offset_ns = 0;
  double lidar_blind_range_m = 0.8;  // FAST-LIVO2 Avia: blind 0.8 m
};

// Throws ConfigError naming key and file on a missing, unknown or out-of-range value.
SensorConfig load_sensor_config(const std::string& path);
SensorConfig parse_sensor_config(const core::ConfigNode& root);
// YAML text that load_sensor_config reads back to the same values.
std::string sensor_config_to_yaml(const SensorConfig& c);

}  // namespace rmgs::sensors
