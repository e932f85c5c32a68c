// A rolling-shutter camera's rows are exposed one after another: row v of H at
// stamp + readout · v / H (sensors.yaml camera.rolling_shutter_readout_ns; the stamp is the
// first row's). While the rows are read the IMU moves; over a readout of tens of ms the
// motion is the state's: R_wi(t + dt) = R_wi · Exp(ω dt), p_wi(t + dt) = p_wi + v_w dt, with ω
// the bias-corrected angular rate (IMU frame, rad/s) and v_w the state's velocity. The visual
// update projects each map point from the pose of the row it lands on.
#pragma once

#include "core/se3.hpp"
#include "frontend/state.hpp"
#include "frontend/visual/pinhole_camera.hpp"

namespace rmgs::frontend {

struct RowMotion {
  double readout_s = 0;                       // first to last row; 0: a global shutter
  core::Vec3 omega_imu = core::Vec3::Zero();  // rad/s, IMU frame, bias removed
};

// A map point as the row that sees it saw it: p_i in I and R_iw (I from W) at that row's
// time. The row is found by projecting at the stamp's pose first, then once more at the
// row's (the second pass moves it by a fraction of a pixel at these rates).
struct RowPoint {
  core::Vec3 p_i;
  core::Mat3 R_iw;
};
RowPoint point_at_row(const PinholeCamera& camera, const RowMotion& motion, const NavState& x,
                      const core::Vec3& p_world);

}  // namespace rmgs::frontend
