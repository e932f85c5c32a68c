#include "sim/presets.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace rmgs::sim {
namespace {

constexpr sensors::TimeNs kStartStamp = 1'700'000'000'000'000'000;  // 2023-11-14T22:13:20Z

std::vector<Eigen::Vector2d> pts(std::initializer_list<std::pair<double, double>> xy) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& [x, y] : xy)
    out.emplace_back(x, y);
  return out;
}

SimPreset small_loop() {
  SimPreset p;
  p.name = "small_loop";
  p.description = "30 s walk around one ~50 m courtyard loop, ending near the start";
  p.duration_s = 30;
  p.seed = 1;
  p.trajectory.waypoints = pts({{0, 0},
                                {7, -0.5},
                                {13, 0.5},
                                {17, 3.5},
                                {16.5, 8},
                                {11, 10},
                                {4, 10},
                                {-1.5, 7.5},
                                {-3, 3}});
  p.trajectory.loops = 1.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.layout.road_half_width = 2.5;  // a footpath: the courtyard is small
  p.layout.building_setback = 2.0;
  p.layout.extent_margin = 30.0;
  return p;
}

SimPreset campus_loop() {
  SimPreset p;
  p.name = "campus_loop";
  p.description = "120 s drive, two laps of a ~150 m campus loop (two revisits)";
  p.duration_s = 120;
  p.seed = 2;
  p.trajectory.waypoints = pts({{0, 0},
                                {18, -2},
                                {36, 0},
                                {50, 6},
                                {54, 18},
                                {46, 28},
                                {30, 30},
                                {16, 24},
                                {4, 27},
                                {-6, 20},
                                {-8, 8}});
  p.trajectory.loops = 2.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.layout.road_half_width = 3.5;
  p.layout.building_setback = 3.0;
  return p;
}

SimPreset long_drive() {
  SimPreset p;
  p.name = "long_drive";
  p.description = "300 s drive, three laps of a ~360 m loop (>1 km)";
  p.duration_s = 300;
  p.seed = 3;
  p.trajectory.waypoints = pts({{0, 0},
                                {30, -4},
                                {60, -2},
                                {90, 4},
                                {115, 14},
                                {124, 36},
                                {112, 58},
                                {88, 66},
                                {64, 60},
                                {46, 48},
                                {26, 54},
                                {4, 60},
                                {-16, 50},
                                {-24, 28},
                                {-16, 8}});
  p.trajectory.loops = 3.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.trajectory.height = 1.8;  // roof-mounted rig
  p.trajectory.bounce_amplitude = 0.01;
  p.trajectory.bounce_wavelength = 6.0;
  p.trajectory.pitch_amplitude_deg = 1.0;  // a car body pitches and rolls less than a hand
  p.trajectory.roll_amplitude_deg = 1.5;
  p.layout.road_half_width = 4.0;
  p.layout.building_setback = 3.0;
  p.road_sample_spacing_m = 2.0;
  return p;
}

// A rounded-rectangle walk whose far side runs through a 30 m corridor (heading -x): the
// loop starts half-way along the near side and closes there.
SimPreset corridor() {
  SimPreset p;
  p.name = "corridor";
  p.description =
      "60 s walk around a ~84 m loop through a 30 m corridor: flat (LiDAR-degenerate), textured";
  p.duration_s = 60;
  p.seed = 4;
  const double straight = 33, side = 1, radius = 2.5, spacing = 1.5;
  const double size_x = straight + 2 * radius, size_y = side + 2 * radius;
  // The centreline starts at the near straight's start; rotate it to start half-way along.
  std::vector<Eigen::Vector2d> loop = rounded_rectangle_centerline(size_x, size_y, radius, spacing);
  const double perimeter = 2 * (straight + side) + 2 * M_PI * radius;
  const auto half_way = static_cast<std::ptrdiff_t>(
      std::lround(0.5 * straight / perimeter * static_cast<double>(loop.size())));
  std::rotate(loop.begin(), loop.begin() + half_way, loop.end());
  p.trajectory.waypoints = loop;
  p.trajectory.loops = 1.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.layout.road_half_width = 2.0;  // a 4 m footpath
  p.layout.building_setback = 2.0;
  p.layout.extent_margin = 30.0;
  CorridorSpec c;  // on the far straight, 1.5 m from either bend
  c.start = {0.5 * straight - 1.5, 0.5 * size_y};
  c.end = {-0.5 * straight + 1.5, 0.5 * size_y};
  c.width = 3.0;
  c.height = 3.0;
  c.wall_thickness = 0.3;
  c.clear_view_m = 40.0;
  p.corridors = {c};
  return p;
}

// Two laps of a rounded rectangle around a block, both straights lined on both sides with
// the same building every 6 m (geometry and texture), the same lamp post in front of each:
// from the road one bay looks like the next, so a loop candidate registers against the
// neighbouring bay as well as against the true one (only the drift gate can tell them
// apart). Starts half-way along the near straight, like `corridor`.
SimPreset facades() {
  SimPreset p;
  p.name = "facades";
  p.description =
      "60 s drive, two laps of a ~143 m block lined with identical facades every 6 m "
      "(aliased loops)";
  p.duration_s = 60;
  p.seed = 5;
  const double straight = 42, side = 14, radius = 5, spacing = 1.5;
  const double size_x = straight + 2 * radius, size_y = side + 2 * radius;
  std::vector<Eigen::Vector2d> loop = rounded_rectangle_centerline(size_x, size_y, radius, spacing);
  const double perimeter = 2 * (straight + side) + 2 * M_PI * radius;
  const auto half_way = static_cast<std::ptrdiff_t>(
      std::lround(0.5 * straight / perimeter * static_cast<double>(loop.size())));
  std::rotate(loop.begin(), loop.begin() + half_way, loop.end());
  p.trajectory.waypoints = loop;
  p.trajectory.loops = 2.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.trajectory.height = 1.8;  // roof-mounted rig
  p.trajectory.bounce_amplitude = 0.01;
  p.trajectory.pitch_amplitude_deg = 1.0;
  p.trajectory.roll_amplitude_deg = 1.5;
  p.layout.road_half_width = 3.0;
  p.layout.building_setback = 2.0;
  p.layout.extent_margin = 10.0;
  p.layout.facade_street.bay_m = 6.0;  // = the road's 6 m dash period: markings repeat too
  p.layout.facade_street.width_m = 5.0;
  p.layout.facade_street.depth_m = 6.0;
  p.layout.facade_street.height_m = 10.0;
  p.layout.facade_street.setback_m = p.layout.building_setback;
  p.road_sample_spacing_m = 1.0;
  return p;
}

// campus_loop's road, walked once with a hand-held rig: the walker's gait bounces, sways
// and nods it, and every ~30 m the operator pans it left and right (±40°) fast enough
// that the yaw rate peaks at ~150°/s; the camera still looks along the road in between.
SimPreset handheld() {
  SimPreset p = campus_loop();
  p.name = "handheld";
  p.description =
      "120 s walk (~1.4 m/s) with a hand-held rig around the ~160 m campus loop: gait "
      "shake and fast pans (yaw rate up to ~150 deg/s)";
  p.duration_s = 120;
  p.seed = 6;
  p.trajectory.loops = 1.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.trajectory.height = 1.3;  // carried at chest height
  p.trajectory.height_amplitude = 0.05;
  p.trajectory.bounce_amplitude = 0.015;   // ~2.5 m/s² at the step frequency
  p.trajectory.bounce_wavelength = 0.7;    // one step
  p.trajectory.pitch_amplitude_deg = 3.0;  // the hand tilts the rig slowly
  p.trajectory.pitch_wavelength = 6.0;
  p.trajectory.roll_amplitude_deg = 2.0;
  p.trajectory.roll_wavelength = 9.0;
  p.trajectory.shake_amplitude_deg = 1.5;
  p.trajectory.shake_wavelength = 1.4;  // one stride: ~1 Hz sway, ~2 Hz nod
  p.trajectory.yaw_amplitude_deg = 40.0;
  p.trajectory.yaw_wavelength = 2.6;  // ~1.9 s per pan at 1.4 m/s
  p.trajectory.yaw_burst_wavelength = 30.0;
  // The campus on a hillside: 3 % along x, 1 % along y, ~2 m of climb around the loop.
  p.trajectory.ground_slope = Eigen::Vector2d(0.03, 0.01);
  return p;
}

// A ~524 m elliptic ring road (100 m × 65 m half axes, tightest bend 42 m radius) driven
// fast (~12 m/s, 43 km/h): twice around in 93 s. long_drive's loop has a 14 m bend, which
// at 12 m/s would mean 10 m/s² sideways; here the acceleration stays under 3.7 m/s².
// A longer speed ramp (a car takes ~6 s to reach 43 km/h) and a stiff car body.
SimPreset drive_fast() {
  SimPreset p = long_drive();
  p.name = "drive_fast";
  p.description = "93 s fast drive (~12 m/s), two laps of a ~524 m elliptic ring road (~1 km)";
  p.duration_s = 93;
  p.seed = 7;
  p.trajectory.waypoints.clear();
  for (int i = 0; i < 16; ++i) {  // from the end of the minor axis: the ramp is on a straight
    const double theta = 0.5 * M_PI + 2 * M_PI * i / 16;
    p.trajectory.waypoints.emplace_back(100 * std::cos(theta), 65 * std::sin(theta));
  }
  p.trajectory.loops = 2.0;
  p.trajectory.nominal_duration = p.duration_s;
  p.trajectory.ramp_duration = 6.0;
  p.trajectory.height_amplitude = 0.1;
  p.trajectory.height_wavelength = 60.0;
  p.trajectory.bounce_amplitude = 0.005;
  p.trajectory.bounce_wavelength = 8.0;
  p.trajectory.pitch_amplitude_deg = 0.5;
  p.trajectory.pitch_wavelength = 30.0;
  p.trajectory.roll_amplitude_deg = 0.8;
  p.trajectory.roll_wavelength = 40.0;
  return p;
}

}  // namespace

CampusLayout preset_layout(const SimPreset& preset, const Trajectory& trajectory) {
  CampusLayout layout = preset.layout;
  // The road is the trajectory's own curve, so the path never crosses buildings.
  layout.road_centerline = trajectory.curve().sample(preset.road_sample_spacing_m);
  layout.ground_slope = preset.trajectory.ground_slope;  // one plane for the scene and path
  layout.terrain = preset.trajectory.terrain;            // one height field for both too
  layout.corridors.clear();
  for (CorridorSpec c : preset.corridors) {
    c.start = trajectory.curve().from_waypoint_frame(c.start);
    c.end = trajectory.curve().from_waypoint_frame(c.end);
    layout.corridors.push_back(c);
  }
  return layout;
}

std::vector<std::pair<double, double>> corridor_passages(const CorridorSpec& corridor,
                                                         const Trajectory& trajectory,
                                                         double duration_s) {
  const Eigen::Vector2d d = corridor.end - corridor.start;
  const double length = d.norm();
  const Eigen::Vector2d axis = d / length, left(-axis.y(), axis.x());
  std::vector<std::pair<double, double>> out;
  bool inside = false;
  const auto steps = static_cast<std::int64_t>(std::floor(duration_s * 100.0));
  for (std::int64_t i = 0; i <= steps; ++i) {
    const double t = 0.01 * static_cast<double>(i);
    const Eigen::Vector3d p = trajectory.pose_scene(t).translation();
    const Eigen::Vector2d q = p.head<2>() - corridor.start;
    const bool in = q.dot(axis) >= 0 && q.dot(axis) <= length &&
                    std::abs(q.dot(left)) <= 0.5 * corridor.width && p.z() < corridor.height;
    if (in && !inside) out.emplace_back(t, t);
    if (in) out.back().second = t;
    inside = in;
  }
  return out;
}

void apply_avia_rig(SimPreset& p) {
  p.start_stamp_ns = kStartStamp;
  // IMU: Avia's internal BMI088 datasheet densities, rounded up (as Kalibr users do).
  p.imu.rate_hz = 200;
  p.imu.noise.rate_hz = 200;
  p.imu.noise.gyro_noise_density = 3.0e-4;      // BMI088: 0.014 °/s/√Hz = 2.4e-4 rad/s/√Hz
  p.imu.noise.accel_noise_density = 2.0e-3;     // BMI088: 175 µg/√Hz = 1.7e-3 m/s²/√Hz
  p.imu.noise.gyro_bias_random_walk = 2.0e-5;   // rad/s²/√Hz
  p.imu.noise.accel_bias_random_walk = 3.0e-4;  // m/s³/√Hz
  p.imu.initial_gyro_bias = Eigen::Vector3d(0.0020, -0.0015, 0.0010);  // rad/s
  p.imu.initial_accel_bias = Eigen::Vector3d(0.030, -0.020, 0.050);    // m/s²
  p.imu.report_in_g = true;                                            // Livox IMUs report g
  // Camera: FAST-LIVO2's 1280x1024 calibration (fx 1293.56944, fy 1293.3155,
  // cx 626.91359, cy 522.799224) at its scale 0.5; distortion k1, k2 of that calibration.
  auto& K = p.camera.intrinsics;
  K.width = 640;
  K.height = 512;
  K.fx = 646.78472;
  K.fy = 646.65775;
  K.cx = 313.456795;
  K.cy = 261.399612;
  K.distortion = {-0.07616, 0.123001, 0.0, 0.0, 0.0};
  // Extrinsics of FAST-LIVO2's avia.yaml: T_imu_lidar (extrinsic_R = I, extrinsic_T) and
  // T_camera_lidar (Rcl, Pcl); T_imu_camera = T_imu_lidar · T_camera_lidar⁻¹.
  p.T_imu_lidar = core::SE3(core::SO3(), Eigen::Vector3d(0.04165, 0.02326, -0.0284));
  Eigen::Matrix3d Rcl;
  Rcl << 0.00610193, -0.999863, -0.0154172, -0.00615449, 0.0153796, -0.999863, 0.999962, 0.00619598,
      -0.0060598;
  const core::SE3 T_camera_lidar(core::SO3::from_matrix(Rcl),
                                 Eigen::Vector3d(0.0194384, 0.104689, -0.0251952));
  p.T_imu_camera = p.T_imu_lidar * T_camera_lidar.inverse();
}

std::vector<std::string> preset_names() {
  return {"small_loop", "campus_loop", "long_drive", "corridor",
          "facades",    "handheld",    "drive_fast"};
}

SimPreset make_preset(const std::string& name) {
  SimPreset p;
  if (name == "small_loop") {
    p = small_loop();
  } else if (name == "campus_loop") {
    p = campus_loop();
  } else if (name == "long_drive") {
    p = long_drive();
  } else if (name == "corridor") {
    p = corridor();
  } else if (name == "facades") {
    p = facades();
  } else if (name == "handheld") {
    p = handheld();
  } else if (name == "drive_fast") {
    p = drive_fast();
  } else {
    std::string valid;
    for (const auto& n : preset_names())
      valid += (valid.empty() ? "" : ", ") + n;
    throw core::InputError("unknown preset '" + name + "' (valid: " + valid + ")");
  }
  apply_avia_rig(p);
  p.layout.seed = p.seed;
  return p;
}

}  // namespace rmgs::sim
