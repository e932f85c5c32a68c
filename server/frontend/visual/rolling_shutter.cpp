#include "frontend/visual/rolling_shutter.hpp"

#include <algorithm>

namespace rmgs::frontend {
namespace {

// I at time dt after the stamp: R_iw(dt) = Exp(ω dt)ᵀ R_iw, p_wi(dt) = p_wi + v dt.
RowPoint at_offset(const RowMotion& m, const NavState& x, const core::Vec3& p_world, double dt) {
  RowPoint r;
  r.R_iw =
      core::SO3::exp(m.omega_imu * dt).matrix().transpose() * x.R_world_imu.matrix().transpose();
  r.p_i = r.R_iw * (p_world - x.p_world_imu - x.v_world * dt);
  return r;
}

}  // namespace

RowPoint point_at_row(const PinholeCamera& camera, const RowMotion& motion, const NavState& x,
                      const core::Vec3& p_world) {
  RowPoint r = at_offset(motion, x, p_world, 0.0);
  if (!(motion.readout_s > 0) || camera.height() <= 0) return r;
  const double per_row = motion.readout_s / camera.height();
  for (int pass = 0; pass < 2; ++pass) {
    const core::Vec3 p_c = camera.T_camera_imu() * r.p_i;
    if (!(p_c.z() > 0)) return r;
    const double row = std::clamp(camera.project(p_c).y(), 0.0, double(camera.height() - 1));
    r = at_offset(motion, x, p_world, row * per_row);
  }
  return r;
}

}  // namespace rmgs::frontend
