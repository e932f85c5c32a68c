#include "frontend/visual/rolling_shutter.hpp"

#include <algorithm>

namespace rmgs::frontend {

RowPoses::RowPoses(const PinholeCamera& camera, const RowMotion& motion, const NavState& x)
    : camera_(camera),
      motion_(motion),
      R_wi_(x.R_world_imu),
      R_iw_(x.R_world_imu.matrix().transpose()),
      p_wi_(x.p_world_imu),
      v_w_(x.v_world),
      dt0_(x.camera_time_correction_s - motion.scheduled_time_correction_s) {
  if (motion.readout_s > 0 && camera.height() > 0) per_row_s_ = motion.readout_s / camera.height();
}

// I at time dt after the stamp: R_iw(dt) = Exp(ω dt)ᵀ R_iw, p_wi(dt) = p_wi + v dt.
RowPoint RowPoses::at_offset(const core::Vec3& p_world, double dt) const {
  RowPoint r;
  r.R_iw = core::SO3::exp(motion_.omega_imu * dt).matrix().transpose() * R_iw_;
  r.p_i = r.R_iw * (p_world - p_wi_ - v_w_ * dt);
  return r;
}

core::SE3 moved_along(const core::SE3& T_world_imu, const core::Vec3& omega_imu,
                      const core::Vec3& v_world, double dt) {
  return core::SE3(T_world_imu.rotation() * core::SO3::exp(omega_imu * dt),
                   T_world_imu.translation() + v_world * dt);
}

core::SE3 RowPoses::first_row_T_world_imu() const {
  return moved_along(core::SE3(R_wi_, p_wi_), motion_.omega_imu, v_w_, dt0_);
}

RowPoint RowPoses::at(const core::Vec3& p_world) const {
  if (per_row_s_ <= 0)
    return dt0_ == 0 ? RowPoint{R_iw_ * (p_world - p_wi_), R_iw_} : at_offset(p_world, dt0_);
  RowPoint r = at_offset(p_world, dt0_);
  for (int pass = 0; pass < 2; ++pass) {
    const core::Vec3 p_c = camera_.T_camera_imu() * r.p_i;
    if (!(p_c.z() > 0)) return r;
    const double row = std::clamp(camera_.project(p_c).y(), 0.0, double(camera_.height() - 1));
    r = at_offset(p_world, dt0_ + row * per_row_s_);
  }
  return r;
}

}  // namespace rmgs::frontend
