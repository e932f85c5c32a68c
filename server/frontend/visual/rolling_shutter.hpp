// A rolling-shutter camera's rows are exposed one after another: row v of H at
// stamp + readout · v / H (sensors.yaml camera.rolling_shutter_readout_ns; the stamp is the
// first row's). While the rows are read the IMU moves; over a readout of tens of ms the
// motion is the state's: R_wi(t + dt) = R_wi · Exp(ω dt), p_wi(t + dt) = p_wi + v_w dt, with ω
// the bias-corrected angular rate (IMU frame, rad/s) and v_w the state's velocity. The visual
// update projects each map point from the pose of the row it lands on.
//
// The same motion model carries the online time offset (camera_calibration.hpp): the state
// sits at the time the image was scheduled for (stamp + offset as estimated then); its
// current estimate puts the first row at dt0 = x.camera_time_correction_s −
// scheduled_time_correction_s from there.
#pragma once

#include "core/se3.hpp"
#include "frontend/state.hpp"
#include "frontend/visual/pinhole_camera.hpp"

namespace rmgs::frontend {

struct RowMotion {
  double readout_s = 0;                       // first to last row; 0: a global shutter
  core::Vec3 omega_imu = core::Vec3::Zero();  // rad/s, IMU frame, bias removed
  // The camera time correction the image's update time was computed with, s.
  double scheduled_time_correction_s = 0;
};

// The IMU pose dt seconds after T_world_imu under the motion model above:
// (R·Exp(ω dt), p + v dt), ω in I (bias removed), v in W. Shared by the rows, the reference
// views re-placed under a new time offset (visual_map.hpp) and the frames' camera pose.
core::SE3 moved_along(const core::SE3& T_world_imu, const core::Vec3& omega_imu,
                      const core::Vec3& v_world, double dt);

// A map point as the row that sees it saw it: p_i in I and R_iw (I from W) at that row's
// time.
struct RowPoint {
  core::Vec3 p_i;
  core::Mat3 R_iw;
};

// The row poses of one image at one state. Built once per image and state (the stamp's
// rotation matrix is computed here, not per point); `camera` must outlive it.
class RowPoses {
 public:
  RowPoses(const PinholeCamera& camera, const RowMotion& motion, const NavState& x);
  // The row is found by projecting at the stamp's pose first, then once more at the row's
  // (the second pass moves it by a small fraction of a pixel at these rates). A global
  // shutter at dt0 = 0 gives the stamp's pose without further work.
  RowPoint at(const core::Vec3& p_world) const;
  // T_world_imu when the first row was exposed (the stamp's pose moved by dt0).
  core::SE3 first_row_T_world_imu() const;

 private:
  RowPoint at_offset(const core::Vec3& p_world, double dt) const;

  const PinholeCamera& camera_;
  RowMotion motion_;
  core::SO3 R_wi_;
  core::Mat3 R_iw_;
  core::Vec3 p_wi_, v_w_;
  double per_row_s_ = 0;
  double dt0_ = 0;  // the first row's time after the state's stamp, s
};

}  // namespace rmgs::frontend
