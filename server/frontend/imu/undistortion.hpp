// Backward propagation (FAST-LIVO2's motion compensation): every LiDAR point, measured at its
// own time, is moved into the IMU frame I at the update time using the IMU poses recorded by
// the forward propagation (imu_propagation.hpp), with the acceleration and angular rate held
// constant between poses. Frames: L LiDAR, I IMU, W world. Time int64 ns on the IMU clock
// (a point's time is scan.stamp + offset_ns + lidar_time_offset_ns). Units SI.
#pragma once

#include <cstddef>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"
#include "frontend/imu/imu_propagation.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

struct UndistortionConfig {
  core::SE3 T_imu_lidar;                  // maps L points into I
  core::TimeNs lidar_time_offset_ns = 0;  // added to LiDAR times to reach the IMU clock
  double blind_range_m = 0.8;             // FAST-LIVO2 Avia: blind 0.8 m (points closer dropped)
};

// T_imu_lidar, lidar_time_offset_ns and lidar_blind_range_m of the rig.
UndistortionConfig undistortion_config_from(const sensors::SensorConfig& c);

// The pose T_world_imu at time t (IMU clock) on the recorded trajectory: from the last pose
// at or before t, R Exp(ω τ) and p + v τ + ½ a_W τ² with τ = t - stamp; before the first pose
// the first one's motion is extrapolated backwards. `poses` must be non-empty and in time
// order (else std::invalid_argument).
core::SE3 imu_pose_at(const std::vector<ImuPose>& poses, core::TimeNs t);

struct UndistortedPoint {
  core::Vec3 p_imu = core::Vec3::Zero();  // m, in I at the update time
  float intensity = 0;                    // as received
  core::TimeNs stamp = 0;                 // the point's own time, IMU clock
};

struct UndistortedScan {
  core::TimeNs stamp = 0;                // the update time: the frame the points are in
  std::vector<UndistortedPoint> points;  // in the scan's order
  std::size_t dropped_zero = 0;          // no-return points (x = y = z = 0) and non-finite ones
  std::size_t dropped_blind = 0;         // closer than blind_range_m to the LiDAR
  std::size_t extrapolated = 0;          // kept, but timed outside the recorded poses
};

// Moves every valid point of `scan` into I at `update_time` through `poses` (typically
// PropagationResult::poses of the propagation that ended at update_time):
//   p_I(update) = T_world_imu(update)⁻¹ T_world_imu(t_point) T_imu_lidar p_L.
// Only the relative motion within `poses` matters, so the poses must all come from one
// propagation (use its own pose at update_time, not a posterior one).
UndistortedScan undistort_scan(const sensors::LidarScan& scan, const std::vector<ImuPose>& poses,
                               core::TimeNs update_time, const UndistortionConfig& config);

}  // namespace rmgs::frontend
