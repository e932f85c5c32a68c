// The hand-held and fast-driving motion (issue 19 item 1): the yaw swing and gait shake
// channels of the trajectory, and the `handheld` and `drive_fast` presets built on them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/imu_model.hpp"
#include "sim/presets.hpp"
#include "sim/ray_caster.hpp"
#include "sim/scene.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The body rate of the poses themselves (central difference of the rotation), rad/s.
Eigen::Vector3d pose_rate(const Trajectory& traj, double t, double h = 1e-4) {
  const core::SO3 Rm = traj.state(t - h).T_world_imu.rotation();
  const core::SO3 Rp = traj.state(t + h).T_world_imu.rotation();
  return (Rm.inverse() * Rp).log() / (2 * h);
}

TEST(MotionChannels, SwingAndShakeDerivativesMatchFiniteDifferences) {
  const Trajectory traj(make_preset("handheld").trajectory);
  const double h = 1e-4;
  // In the ramp, in a burst of pans, between bursts and late in the loop.
  for (double t : {3.1, 4.4, 9.3, 14.0, 21.7, 37.2, 66.6, 101.9}) {
    const TrajectoryState s = traj.state(t), sp = traj.state(t + h), sm = traj.state(t - h);
    const Eigen::Vector3d v_fd =
        (sp.T_world_imu.translation() - sm.T_world_imu.translation()) / (2 * h);
    const Eigen::Vector3d a_fd = (sp.velocity - sm.velocity) / (2 * h);
    const Eigen::Vector3d dw_fd = (sp.angular_velocity - sm.angular_velocity) / (2 * h);
    EXPECT_LT((s.velocity - v_fd).norm(), 1e-6) << t;
    EXPECT_LT((s.acceleration - a_fd).norm(), 1e-5) << t;
    EXPECT_LT((s.angular_velocity - pose_rate(traj, t)).norm(), 1e-6) << t;
    EXPECT_LT((s.angular_acceleration - dw_fd).norm(), 1e-4) << t;
  }
}

TEST(MotionChannels, ZeroAmplitudesLeaveThePosesBitIdentical) {
  const TrajectoryParams base = make_preset("campus_loop").trajectory;
  TrajectoryParams other = base;  // every new knob but the amplitudes changed
  other.yaw_wavelength = 1.7;
  other.yaw_burst_wavelength = 11.0;
  other.shake_wavelength = 0.9;
  const Trajectory a(base), b(other);
  for (double t : {0.0, 3.3, 17.1, 64.2, 119.9}) {
    const TrajectoryState sa = a.state(t), sb = b.state(t);
    EXPECT_EQ(sa.T_world_imu.matrix(), sb.T_world_imu.matrix()) << t;
    EXPECT_EQ(sa.angular_velocity, sb.angular_velocity) << t;
    EXPECT_EQ(sa.angular_acceleration, sb.angular_acceleration) << t;
  }
  // And a swing does change them.
  other.yaw_amplitude_deg = 10;
  EXPECT_GT((Trajectory(other).state(17.1).T_world_imu.rotation().inverse() *
             a.state(17.1).T_world_imu.rotation())
                .log()
                .norm(),
            1e-3);
}

TEST(MotionChannels, ABurstWavelengthGroupsThePansWithCalmBetween) {
  TrajectoryParams p = make_preset("small_loop").trajectory;
  p.yaw_amplitude_deg = 30;
  p.yaw_wavelength = 2.0;
  p.yaw_burst_wavelength = 25.0;  // ~2 bursts per ~52 m loop
  const Trajectory traj(p);
  // The swing's yaw offset from the same path without it, over the moving part.
  TrajectoryParams calm = p;
  calm.yaw_amplitude_deg = 0;
  const Trajectory road(calm);
  double largest = 0, smallest_window = 1e9;
  for (double t = 6; t < 29; t += 0.5) {
    double window = 0;  // the largest offset within 1 s: one half swing
    for (double dt = 0; dt < 1.0; dt += 0.02) {
      const double off = (road.state(t + dt).T_world_imu.rotation().inverse() *
                          traj.state(t + dt).T_world_imu.rotation())
                             .log()
                             .norm();
      window = std::max(window, off);
    }
    largest = std::max(largest, window);
    smallest_window = std::min(smallest_window, window);
  }
  EXPECT_GT(largest, 25 * kDeg);         // full pans inside a burst ...
  EXPECT_LT(smallest_window, 3 * kDeg);  // ... and nearly none between bursts
}

TEST(HandheldPreset, PansAtUpTo150DegPerSecondAtWalkingSpeed) {
  const SimPreset p = make_preset("handheld");
  const Trajectory traj(p.trajectory);
  ImuModel imu(p.imu, p.seed, /*noise_free=*/true);
  double peak_yaw_rate = 0, worst_rate_error = 0, peak_roll_rate = 0, peak_pitch_rate = 0;
  for (int i = 0; i * 0.005 <= p.duration_s; ++i) {
    const double t = i * 0.005;
    const TrajectoryState s = traj.state(t);
    const sensors::ImuSample reading = imu.measure(s, static_cast<sensors::TimeNs>(i) * 5'000'000);
    // The gyro the bag records is the rate of the ground-truth poses.
    if (t > 1e-3 && i % 10 == 0)
      worst_rate_error = std::max(worst_rate_error, (reading.gyro - pose_rate(traj, t)).norm());
    peak_yaw_rate = std::max(peak_yaw_rate, std::abs(reading.gyro.z()));
    peak_roll_rate = std::max(peak_roll_rate, std::abs(reading.gyro.x()));
    peak_pitch_rate = std::max(peak_pitch_rate, std::abs(reading.gyro.y()));
  }
  EXPECT_LT(worst_rate_error, 1e-6);
  EXPECT_GT(peak_yaw_rate, 130 * kDeg);
  EXPECT_LT(peak_yaw_rate, 170 * kDeg);
  // The shake moves the other axes too, less than the pans.
  EXPECT_GT(peak_roll_rate, 10 * kDeg);
  EXPECT_GT(peak_pitch_rate, 10 * kDeg);
  EXPECT_LT(std::max(peak_roll_rate, peak_pitch_rate), peak_yaw_rate);
  // Walking pace: path length over the time in motion (the ramp counts half).
  const double moving =
      p.duration_s - p.trajectory.static_duration - 0.5 * p.trajectory.ramp_duration;
  EXPECT_NEAR(traj.loop_length() * p.trajectory.loops / moving, 1.4, 0.15);
  EXPECT_NEAR(traj.cruise_speed(), 1.4, 0.15);
}

TEST(DriveFastPreset, CruisesAt12MetresPerSecondWithACarsAccelerations) {
  const SimPreset p = make_preset("drive_fast");
  const Trajectory traj(p.trajectory);
  EXPECT_NEAR(traj.cruise_speed(), 12.0, 0.5);
  double min_speed = 1e9, max_speed = 0, peak_accel = 0;
  const double cruise_from = p.trajectory.static_duration + p.trajectory.ramp_duration;
  for (double t = 0; t <= p.duration_s; t += 0.01) {
    const TrajectoryState s = traj.state(t);
    peak_accel = std::max(peak_accel, s.acceleration.head<2>().norm());
    if (t < cruise_from) continue;
    min_speed = std::min(min_speed, s.velocity.norm());
    max_speed = std::max(max_speed, s.velocity.norm());
  }
  EXPECT_GT(min_speed, 11.5);  // measured 11.94–12.10: arc length is not uniform in u
  EXPECT_LT(max_speed, 12.5);
  EXPECT_LT(peak_accel, 4.5);  // m/s² (3.7 measured): a car on a ring road, not a race car
}

TEST(MotionPresets, LoopsCloseAfterWholeLaps) {
  for (const char* name : {"handheld", "drive_fast"}) {
    const SimPreset p = make_preset(name);
    const Trajectory traj(p.trajectory);
    EXPECT_EQ(p.trajectory.loops, std::round(p.trajectory.loops)) << name;
    const core::SE3 end = traj.pose_world(p.duration_s);
    EXPECT_LT(end.translation().norm(), 1e-6) << name;
    EXPECT_LT(end.rotation().log().norm(), 1e-6) << name;
    EXPECT_LT(traj.curve().max_curvature(), 1.0 / 3.0) << name;
  }
}

TEST(MotionPresets, AreListedAfterTheOriginalFive) {
  const auto names = preset_names();
  ASSERT_EQ(names.size(), 7u);
  EXPECT_EQ(names[4], "facades");
  EXPECT_EQ(names[5], "handheld");
  EXPECT_EQ(names[6], "drive_fast");
  for (const auto& name : names)
    EXPECT_EQ(make_preset(name).name, name);
}

// The height of the surface straight below the IMU at time t (scene frame), m.
double surface_below(const RayCaster& caster, const Trajectory& traj, double t) {
  const Eigen::Vector3d p = traj.pose_scene(t).translation();
  const Hit hit = caster.cast(Ray{p.cast<float>(), -Eigen::Vector3f::UnitZ(), 10.0f});
  return hit.valid ? hit.point.z() : -1e9;
}

TEST(SlopedGround, TheSceneAndThePathFollowOnePlane) {
  SimPreset p = make_preset("handheld");
  const Eigen::Vector2d slope = p.trajectory.ground_slope;
  ASSERT_GT(slope.norm(), 0.02);
  const Trajectory sloped(p.trajectory);
  const Scene hill = build_campus(preset_layout(p, sloped));
  p.trajectory.ground_slope.setZero();
  const Trajectory level(p.trajectory);
  const Scene flat = build_campus(preset_layout(p, level));
  ASSERT_EQ(hill.vertices.size(), flat.vertices.size());  // the same campus, sheared
  const RayCaster on_hill(hill), on_flat(flat);
  double lowest = 1e9, highest = -1e9;
  for (double t = 0; t <= p.duration_s; t += 1.0) {
    const Eigen::Vector3d a = sloped.pose_scene(t).translation();
    const Eigen::Vector3d b = level.pose_scene(t).translation();
    const double ground = slope.dot(a.head<2>());
    EXPECT_LT((a.head<2>() - b.head<2>()).norm(), 1e-12) << t;  // same plan view
    EXPECT_NEAR(a.z() - b.z(), ground, 1e-9) << t;
    // The road lies on the plane, and the rig as high above it as on the level campus.
    EXPECT_NEAR(surface_below(on_hill, sloped, t), ground + kRoadSurfaceHeight, 2e-3) << t;
    EXPECT_NEAR(surface_below(on_flat, level, t), kRoadSurfaceHeight, 2e-3) << t;
    lowest = std::min(lowest, a.z());
    highest = std::max(highest, a.z());
  }
  EXPECT_GT(highest - lowest, 1.5);  // a climb the filter has to track
  // The world frame still starts at the first pose.
  EXPECT_LT(sloped.pose_world(0).translation().norm(), 1e-12);
}

TEST(SlopedGround, RejectsASlopeNoRoadHas) {
  TrajectoryParams t = make_preset("small_loop").trajectory;
  t.ground_slope = Eigen::Vector2d(0.2, 0);
  EXPECT_THROW(Trajectory{t}, std::invalid_argument);
  CampusLayout layout = make_preset("small_loop").layout;
  layout.road_centerline = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  layout.ground_slope = Eigen::Vector2d(0, -0.3);
  EXPECT_THROW(build_campus(layout), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::sim
