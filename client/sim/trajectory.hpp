// The ground-truth motion of the IMU: a smooth closed path along the road loop, with every
// derivative analytic so the simulated IMU is exact.
//
// Timeline: static for `static_duration` (the IMU initializer needs it), then the speed
// ramps up smoothly (quintic, so acceleration and jerk are continuous) over
// `ramp_duration` to the cruise speed, which is kept to the end. The path parameter u
// (loops travelled) drives everything: position on the road curve, height undulation,
// pitch/roll oscillations, yaw = road heading plus an optional yaw swing and gait shake.
// Every oscillation has a whole number of cycles per loop (the loop closes) and is a sum
// of sines of u, so it is 0 at u = 0: the first pose is level and faces along the road.
//
// Frames: the scene frame S is the campus mesh's frame (road on z = 0, or on the sloped
// ground plane through the origin). The world frame W (DESIGN.md §4: gravity aligned,
// origin at the first IMU pose) is S shifted down by the IMU height:
// T_W_S = (I, (0, 0, -height)). The first pose T_W_I(0) is the identity.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/se3.hpp"
#include "sim/loop_curve.hpp"

namespace rmgs::sim {

class Terrain;

struct TrajectoryParams {
  // The road loop in any planar frame (metres); the curve is moved to start at the origin.
  std::vector<Eigen::Vector2d> waypoints;
  int harmonics = 0;                // of the loop curve; 0 = automatic
  double loops = 1.0;               // loops travelled in `nominal_duration`
  double nominal_duration = 30;     // s; sets the cruise speed with `loops`
  double static_duration = 2.5;     // s at rest at the start
  double ramp_duration = 3.0;       // s from rest to cruise speed
  double height = 1.5;              // IMU height above the ground plane z = 0, m
  double height_amplitude = 0.15;   // slow height undulation, m
  double height_wavelength = 25.0;  // m of path per period
  double bounce_amplitude = 0.02;   // fast bounce (gait / suspension), m
  double bounce_wavelength = 3.0;   // m
  double pitch_amplitude_deg = 2.0;
  double pitch_wavelength = 9.0;  // m
  double roll_amplitude_deg = 2.5;
  double roll_wavelength = 13.0;  // m
  // Yaw swing about the road heading (a hand-held rig panned left and right), 0 = none:
  // A sin(2πk u) with k cycles per loop nearest to loop length / wavelength. With a burst
  // wavelength the swing is modulated by sin²(π k_b u), so the pans come in bursts, one per
  // burst wavelength, with calm walking between them. Peak yaw rate ≈ 2π A v / wavelength.
  double yaw_amplitude_deg = 0;
  double yaw_wavelength = 4.0;      // m of path per swing period
  double yaw_burst_wavelength = 0;  // m of path per burst; 0 = a steady swing
  // Gait shake (a hand carried by a walker), 0 = none: roll sways at the stride
  // (k = loop length / shake wavelength cycles per loop), pitch nods at the step (2k), and
  // all three axes jitter at higher harmonics; `shake_amplitude_deg` is the amplitude of
  // each axis' main sine.
  double shake_amplitude_deg = 0;
  double shake_wavelength = 1.4;  // m of path per stride (two steps)
  // Sloped ground (CampusLayout::ground_slope, the same plane in the curve's frame, which
  // is the scene frame): the height follows z += slope · (x, y), the attitude does not (a
  // walker stays upright). Zero = level; |slope| <= 0.15 per axis.
  Eigen::Vector2d ground_slope = Eigen::Vector2d::Zero();
  // Hills and speed humps (terrain.hpp; null or without either: the flat road): the height
  // follows them under the road, and pitch and roll follow its grade and cross slope (a
  // vehicle on its wheels), on top of the channels above. Not with a ground slope.
  std::shared_ptr<const Terrain> terrain;
};

// The state of the IMU frame I at one time, in the world frame W.
struct TrajectoryState {
  double t = 0;                                                    // s since the start
  core::SE3 T_world_imu;                                           // pose
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();              // m/s, world
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();          // m/s², world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();      // rad/s, IMU frame
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();  // rad/s², IMU frame
};

class Trajectory {
 public:
  explicit Trajectory(const TrajectoryParams& params);

  // t: seconds since the start (any t >= 0; before 0 it is static).
  TrajectoryState state(double t) const;
  core::SE3 pose_world(double t) const;  // T_W_I(t)
  core::SE3 pose_scene(double t) const;  // T_S_I(t), for casting rays into the scene
  const core::SE3& T_scene_world() const { return T_scene_world_; }

  const LoopCurve& curve() const { return curve_; }
  const TrajectoryParams& params() const { return params_; }
  double loop_length() const { return curve_.length(); }  // m
  double cruise_speed() const { return speed_; }          // mean m/s along the loop
  // Loops travelled at time t, and its first three time derivatives.
  void path_parameter(double t, double& u, double& du, double& ddu, double& dddu) const;

 private:
  struct Channels;  // scalar functions of u and their u-derivatives
  void channels(double u, Channels& c) const;
  void add_swing_and_shake(double u, Channels& c) const;
  void add_terrain(double u, Channels& c) const;

  TrajectoryParams params_;
  LoopCurve curve_;
  double speed_ = 0;                    // m/s
  double k_height_ = 0, k_bounce_ = 0;  // cycles per loop (integers: the loop closes)
  double k_pitch_ = 0, k_roll_ = 0;
  double k_yaw_ = 0, k_yaw_burst_ = 0, k_shake_ = 0;
  core::SE3 T_scene_world_;
};

}  // namespace rmgs::sim
