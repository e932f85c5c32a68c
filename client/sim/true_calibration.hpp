// The rig calibration the data is really made with (realism profile, CalibrationErrors):
// sensors.yaml keeps the nominal (the preset's) extrinsics and zero time offsets, while the
// LiDAR and the camera are simulated with these. Drawn once per dataset from the preset's
// seed through its own stream, so the same seed and options give the same truth.
//
// Frames: T_imu_x maps sensor frame x to the IMU frame I. The true extrinsic is the nominal
// one with its rotation turned by `rotation_deg` about a seeded unit axis (IMU frame) and
// its translation moved by `translation_m` along a seeded unit direction (IMU frame):
//   R_true = Exp(θ·axis) · R_nominal,   t_true = t_nominal + d·direction,
// so the rotation error is exactly θ and the lever-arm error exactly d.
//
// Time offsets: a sensor's stamp is its true capture time (the IMU clock) plus the offset,
// so the image stamped t shows the scene at t − offset, and the LiDAR point stamped
// t + offset_ns fired at t + offset_ns − offset. The front-end adds sensors.yaml's
// *_time_offset_ns to a stamp to reach the IMU clock, so the value that would make the data
// exact is −offset (yaml_*_time_offset_ns).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/se3.hpp"
#include "sensors/types.hpp"

namespace rmgs::sim {

struct CalibrationErrors;

struct TrueExtrinsic {
  core::SE3 T_imu_sensor;                                      // the true extrinsic
  Eigen::Vector3d rotation_axis = Eigen::Vector3d::UnitZ();    // unit, IMU frame
  Eigen::Vector3d translation_dir = Eigen::Vector3d::UnitX();  // unit, IMU frame
};

struct TrueCalibration {
  TrueExtrinsic lidar, camera;
  sensors::TimeNs lidar_time_offset_ns = 0;   // LiDAR stamp − true firing time
  sensors::TimeNs camera_time_offset_ns = 0;  // camera stamp − true capture time
};

// All-zero errors give the nominal extrinsics and zero offsets (and draw nothing that any
// other effect uses). Throws core::InputError for a rotation of 180° or more, or a time
// offset of 1000 ms or more.
TrueCalibration draw_true_calibration(const CalibrationErrors& errors,
                                      const core::SE3& nominal_T_imu_lidar,
                                      const core::SE3& nominal_T_imu_camera, std::uint64_t seed);

// The manifest's realism.truth.calibration: true extrinsics (translation, rotation_wxyz),
// drawn axes, offsets, and the sensors.yaml values that would make the data exact.
nlohmann::json true_calibration_json(const TrueCalibration& truth);

}  // namespace rmgs::sim
