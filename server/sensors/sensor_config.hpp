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

// Continuous-time noise densities (Kalibr convention), the filter's IMU noise (the front-end
// converts them to per-sample variances at rate_hz, frontend/imu/imu_propagation.hpp).
// Defaults: FAST-LIVO2's Avia filter values (imu/acc_cov 0.5, gyr_cov 0.3, b_acc_cov and
// b_gyr_cov 1e-4) are per-sample variances at 200 Hz; a density is sqrt(variance / rate):
// accel sqrt(0.5 / 200) = 0.05, gyro sqrt(0.3 / 200) = 0.0387, bias sqrt(1e-4 / 200) = 7.07e-4.
struct ImuNoise {
  double gyro_noise_density = 0.0387298335;      // rad/s/√Hz
  double accel_noise_density = 0.05;             // m/s²/√Hz
  double gyro_bias_random_walk = 7.0710678e-4;   // rad/s²/√Hz
  double accel_bias_random_walk = 7.0710678e-4;  // m/s³/√Hz
  double rate_hz = 200;  // the IMU's sample rate (FAST-LIVO2 Avia: 200 Hz), Hz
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
  // Rolling shutter: the camera's readout time, first row to last, ns (YAML
  // camera.rolling_shutter_readout_ns): row r of H is exposed at stamp + r · readout / H, the
  // stamp being the first row's time. 0: a global shutter (the key is then not written).
  core::TimeNs camera_rolling_shutter_readout_ns = 0;
  double lidar_blind_range_m = 0.8;  // FAST-LIVO2 Avia: blind 0.8 m
};

// Throws ConfigError naming key and file on a missing, unknown or out-of-range value.
SensorConfig load_sensor_config(const std::string& path);
SensorConfig parse_sensor_config(const core::ConfigNode& root);
// YAML text that load_sensor_config reads back to the same values.
std::string sensor_config_to_yaml(const SensorConfig& c);

}  // namespace rmgs::sensors
