#include <gtest/gtest.h>

#include "core/se3.hpp"
#include "frontend/visual/rolling_shutter.hpp"
#include "visual_test_scene.hpp"

namespace rmgs::frontend {
namespace {

using visual_test::rig_intrinsics;
using visual_test::rig_T_imu_camera;

NavState moving_state() {
  NavState x;
  x.R_world_imu = core::SO3::exp(core::Vec3(0.05, -0.02, 0.4));
  x.p_world_imu = core::Vec3(1.0, -2.0, 1.5);
  x.v_world = core::Vec3(1.5, 0.3, 0.0);
  return x;
}

// A point in front of the camera at pixel u, depth z, seen at the state x (global shutter).
core::Vec3 world_point_at(const PinholeCamera& cam, const NavState& x, const Eigen::Vector2d& u,
                          double z) {
  return x.T_world_imu() * (cam.T_imu_camera() * cam.unproject(u, z));
}

TEST(RollingShutter, AGlobalShutterProjectsFromTheStamp) {
  const PinholeCamera cam(rig_intrinsics(), rig_T_imu_camera());
  const NavState x = moving_state();
  const core::Vec3 p_w = world_point_at(cam, x, {300, 400}, 6.0);
  const RowPoint r = RowPoses(cam, RowMotion{0.0, core::Vec3(0, 0, 0.8)}, x).at(p_w);
  const core::Vec3 expected = x.R_world_imu.matrix().transpose() * (p_w - x.p_world_imu);
  EXPECT_LT((r.p_i - expected).norm(), 1e-12);
  EXPECT_LT((cam.project(cam.T_camera_imu() * r.p_i) - Eigen::Vector2d(300, 400)).norm(), 1e-9);
}

// The point is seen from the pose of its own row: the row it lands on is the row whose time
// was used (self-consistent to a small fraction of a pixel), and that pose is the state
// moved by (Exp(ω dt), v dt).
TEST(RollingShutter, EachRowSeesFromItsOwnTime) {
  const PinholeCamera cam(rig_intrinsics(), rig_T_imu_camera());
  const NavState x = moving_state();
  const RowMotion m{0.030, core::Vec3(0.1, -0.2, 1.2)};  // 30 ms readout, a fast turn
  for (const double row : {20.0, 240.0, 440.0}) {
    const core::Vec3 p_w = world_point_at(cam, x, {320, row}, 8.0);
    const RowPoint r = RowPoses(cam, m, x).at(p_w);
    const double seen_row = cam.project(cam.T_camera_imu() * r.p_i).y();
    const double dt = m.readout_s * seen_row / cam.height();
    const core::SO3 R_row = x.R_world_imu * core::SO3::exp(m.omega_imu * dt);
    const core::Vec3 p_row = x.p_world_imu + x.v_world * dt;
    const core::Vec3 expected = R_row.matrix().transpose() * (p_w - p_row);
    // The second pass leaves the row slightly off (2.4e-5 m at 8 m measured at row 440:
    // 0.0014 px); 1e-4 m is a hundredth of a pixel.
    EXPECT_LT((r.p_i - expected).norm(), 1e-4) << "row " << row;
    // And the rows later in the readout move further from the stamp's projection.
    const double shift =
        (cam.project(cam.T_camera_imu() * r.p_i) - Eigen::Vector2d(320, row)).norm();
    EXPECT_GT(shift, 0.9 * 1.2 * dt * cam.fx()) << "row " << row;
    EXPECT_LT(shift, 1.3 * 1.2 * dt * cam.fx() + 1.0) << "row " << row;
  }
}

}  // namespace
}  // namespace rmgs::frontend
