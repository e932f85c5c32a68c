#include <gtest/gtest.h>

#include <cmath>

#include "sim/imu_model.hpp"
#include "sim/presets.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {
namespace {

Trajectory small_loop_trajectory() {
  return Trajectory(make_preset("small_loop").trajectory);
}

TEST(Trajectory, StartsStaticAtTheWorldOrigin) {
  const Trajectory traj = small_loop_trajectory();
  for (double t : {0.0, 1.0, 2.4}) {
    const TrajectoryState s = traj.state(t);
    EXPECT_LT(s.T_world_imu.translation().norm(), 1e-12) << t;
    EXPECT_LT(s.T_world_imu.rotation().log().norm(), 1e-12) << t;
    EXPECT_LT(s.velocity.norm(), 1e-12);
    EXPECT_LT(s.angular_velocity.norm(), 1e-12);
    // A static IMU measures +1 g up.
    EXPECT_NEAR((specific_force(s) - Eigen::Vector3d(0, 0, 9.80665)).norm(), 0.0, 1e-12);
  }
  // Then it moves.
  EXPECT_GT(traj.state(10.0).velocity.norm(), 0.5);
}

TEST(Trajectory, DerivativesMatchFiniteDifferences) {
  const Trajectory traj = small_loop_trajectory();
  const double h = 1e-4;
  for (double t : {3.0, 4.2, 5.3, 9.0, 17.7, 26.1}) {
    const TrajectoryState s = traj.state(t), sp = traj.state(t + h), sm = traj.state(t - h);
    const Eigen::Vector3d v_fd =
        (sp.T_world_imu.translation() - sm.T_world_imu.translation()) / (2 * h);
    const Eigen::Vector3d a_fd = (sp.velocity - sm.velocity) / (2 * h);
    const Eigen::Vector3d w_fd =
        (sm.T_world_imu.rotation().inverse() * sp.T_world_imu.rotation()).log() / (2 * h);
    const Eigen::Vector3d dw_fd = (sp.angular_velocity - sm.angular_velocity) / (2 * h);
    EXPECT_LT((s.velocity - v_fd).norm(), 1e-6) << t;
    EXPECT_LT((s.acceleration - a_fd).norm(), 1e-5) << t;
    EXPECT_LT((s.angular_velocity - w_fd).norm(), 1e-6) << t;
    EXPECT_LT((s.angular_acceleration - dw_fd).norm(), 1e-4) << t;
  }
}

TEST(Trajectory, ExcitesAllSixDegreesOfFreedom) {
  const Trajectory traj = small_loop_trajectory();
  Eigen::Vector3d max_w = Eigen::Vector3d::Zero(), max_a = Eigen::Vector3d::Zero();
  for (double t = 6; t < 29; t += 0.01) {
    const TrajectoryState s = traj.state(t);
    max_w = max_w.cwiseMax(s.angular_velocity.cwiseAbs());
    max_a = max_a.cwiseMax((s.T_world_imu.rotation().inverse() * s.acceleration).cwiseAbs());
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(max_w[i], 0.03) << "axis " << i;  // rad/s
    EXPECT_GT(max_a[i], 0.1) << "axis " << i;   // m/s²
  }
}

TEST(Trajectory, PresetLoopsCloseAndHaveTheAdvertisedLength) {
  struct Expect {
    const char* name;
    double min_path, max_path;
  };
  for (const Expect& e : {Expect{"small_loop", 40, 60}, Expect{"campus_loop", 250, 350},
                          Expect{"long_drive", 1000, 1300}, Expect{"facades", 250, 320}}) {
    const SimPreset p = make_preset(e.name);
    const Trajectory traj(p.trajectory);
    const double path = traj.loop_length() * p.trajectory.loops;
    EXPECT_GT(path, e.min_path) << e.name;
    EXPECT_LT(path, e.max_path) << e.name;
    // Whole loops in the nominal duration: the end pose is the start pose.
    const core::SE3 end = traj.pose_world(p.duration_s);
    EXPECT_LT(end.translation().norm(), 1e-6) << e.name;
    EXPECT_LT(end.rotation().log().norm(), 1e-6) << e.name;
    // Walkable / drivable: no curve tighter than a 3 m radius.
    EXPECT_LT(traj.curve().max_curvature(), 1.0 / 3.0) << e.name;
  }
}

TEST(LoopCurve, InterpolatesTheWaypointsUpToARigidMotion) {
  const std::vector<Eigen::Vector2d> w = {{0, 0}, {10, 0}, {12, 6}, {5, 9}, {-2, 5}};
  const LoopCurve c = LoopCurve::fit(w);
  // Distances between the interpolated points are those of the waypoints.
  std::vector<double> s(w.size() + 1, 0);
  for (std::size_t j = 0; j < w.size(); ++j)
    s[j + 1] = s[j] + (w[(j + 1) % w.size()] - w[j]).norm();
  for (std::size_t j = 1; j < w.size(); ++j) {
    const double d = (c.point(s[j] / s.back()) - c.point(0)).norm();
    EXPECT_NEAR(d, (w[j] - w[0]).norm(), 1e-6);
  }
  EXPECT_LT(c.point(0).norm(), 1e-12);
}

}  // namespace
}  // namespace rmgs::sim
