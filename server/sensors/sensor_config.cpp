#include "sensors/sensor_config.hpp"

#include <cmath>

namespace rmgs::sensors {
namespace {

// A transform as `{translation: [x, y, z], rotation_wxyz: [w, x, y, z]}` or as
// `{matrix: [16 numbers, row-major]}`.
core::SE3 parse_pose(const core::ConfigNode& parent, const std::string& key) {
  const core::ConfigNode n = parent.child(key);
  core::SE3 T;
  if (n.has("matrix")) {
    if (n.has("translation") || n.has("rotation_wxyz"))
      n.fail("matrix", "give either matrix or translation + rotation_wxyz, not both");
    const auto m = n.get_fixed_list("matrix", 16);
    core::Mat4 M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        M(r, c) = m[4 * r + c];
    const core::Mat3 R = M.topLeftCorner<3, 3>();
    if ((R * R.transpose() - core::Mat3::Identity()).norm() > 1e-3 || R.determinant() < 0)
      n.fail("matrix", "the rotation block is not a rotation (R Rᵀ ≠ I or det < 0)");
    if (M.row(3).transpose() != Eigen::Vector4d(0, 0, 0, 1))
      n.fail("matrix", "the last row must be 0 0 0 1");
    T = core::SE3::from_matrix(M);
  } else {
    const auto t = n.get_fixed_list("translation", 3);
    const auto q = n.get_fixed_list("rotation_wxyz", 4);
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(norm - 1.0) > 1e-3)
      n.fail("rotation_wxyz", "quaternion norm " + std::to_string(norm) + " is not 1");
    T = core::SE3(core::SO3::from_wxyz(q[0], q[1], q[2], q[3]), core::Vec3(t[0], t[1], t[2]));
  }
  n.check_no_unknown_keys();
  return T;
}

AccelUnit parse_accel_unit(const core::ConfigNode& n) {
  const std::string u = n.get_choice("accel_unit", "auto", {"auto", "mps2", "g"});
  if (u == "g") return AccelUnit::kG;
  if (u == "mps2") return AccelUnit::kMetersPerSecond2;
  return AccelUnit::kUnknown;
}

const char* accel_unit_name(AccelUnit u) {
  switch (u) {
    case AccelUnit::kG:
      return "g";
    case AccelUnit::kMetersPerSecond2:
      return "mps2";
    case AccelUnit::kUnknown:
      break;
  }
  return "auto";
}

std::string num(double v) {
  return core::format_number(v);
}

void emit_pose(YAML::Emitter& e, const char* key, const core::SE3& T) {
  const auto q = T.rotation().wxyz();
  const auto& t = T.translation();
  e << YAML::Key << key << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "translation" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double v : {t.x(), t.y(), t.z()})
    e << num(v);
  e << YAML::EndSeq;
  e << YAML::Key << "rotation_wxyz" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double v : q)
    e << num(v);
  e << YAML::EndSeq;
  e << YAML::EndMap;
}

}  // namespace

SensorConfig parse_sensor_config(const core::ConfigNode& root) {
  SensorConfig c;
  c.name = root.get_or<std::string>("name", "");

  const core::ConfigNode cam = root.child("camera");
  c.has_camera = cam.get_or<bool>("enabled", true);
  // A disabled camera may keep its intrinsics in the file; they are still validated.
  if (c.has_camera || cam.has("width")) {
    cam.get_choice("model", "pinhole", {"pinhole"});
    auto& K = c.camera;
    K.width = cam.get_in_range<std::uint32_t>("width", 0, 1, 16384);
    K.height = cam.get_in_range<std::uint32_t>("height", 0, 1, 16384);
    K.fx = cam.get_in_range<double>("fx", 0, 1e-3, 1e6);
    K.fy = cam.get_in_range<double>("fy", 0, 1e-3, 1e6);
    K.cx = cam.get_in_range<double>("cx", 0, -1e5, 1e5);
    K.cy = cam.get_in_range<double>("cy", 0, -1e5, 1e5);
    if (cam.has("distortion")) {
      const auto d = cam.get<std::vector<double>>("distortion");
      if (d.size() > 5) cam.fail("distortion", "at most 5 values (k1 k2 p1 p2 k3)");
      for (std::size_t i = 0; i < d.size(); ++i)
        K.distortion[i] = d[i];
    }
  }
  // A readout beyond a second is no camera's: treat it as a typo (or a µs / ns mix-up).
  c.camera_rolling_shutter_readout_ns =
      cam.get_in_range<std::int64_t>("rolling_shutter_readout_ns", 0, 0, 1'000'000'000);
  cam.check_no_unknown_keys();

  const core::ConfigNode ext = root.child("extrinsics");
  c.T_imu_lidar = parse_pose(ext, "T_imu_lidar");
  if (c.has_camera || ext.has("T_imu_camera")) c.T_imu_camera = parse_pose(ext, "T_imu_camera");
  ext.check_no_unknown_keys();

  const core::ConfigNode imu = root.child("imu");
  c.accel_unit = parse_accel_unit(imu);
  auto& N = c.imu_noise;  // defaults: FAST-LIVO2 Avia as densities (ImuNoise)
  N.rate_hz = imu.get_in_range<double>("rate_hz", N.rate_hz, 1.0, 10000.0);
  // The white-noise densities are the filter's process noise: zero would claim a perfect IMU.
  N.gyro_noise_density =
      imu.get_in_range<double>("gyro_noise_density", N.gyro_noise_density, 1e-9, 100.0);
  N.accel_noise_density =
      imu.get_in_range<double>("accel_noise_density", N.accel_noise_density, 1e-9, 100.0);
  N.gyro_bias_random_walk =
      imu.get_in_range<double>("gyro_bias_random_walk", N.gyro_bias_random_walk, 0.0, 10.0);
  N.accel_bias_random_walk =
      imu.get_in_range<double>("accel_bias_random_walk", N.accel_bias_random_walk, 0.0, 10.0);
  imu.check_no_unknown_keys();

  if (auto t = root.optional_child("time_offsets")) {
    // One second either way is far beyond any real rig's clock offset: treat it as a typo.
    c.lidar_time_offset_ns =
        t->get_in_range<std::int64_t>("lidar_ns", 0, -1'000'000'000, 1'000'000'000);
    c.camera_time_offset_ns =
        t->get_in_range<std::int64_t>("camera_ns", 0, -1'000'000'000, 1'000'000'000);
    t->check_no_unknown_keys();
  }
  if (auto l = root.optional_child("lidar")) {
    c.lidar_blind_range_m = l->get_in_range<double>("blind_range_m", 0.8, 0.0, 100.0);
    l->check_no_unknown_keys();
  }
  root.check_no_unknown_keys();
  return c;
}

SensorConfig load_sensor_config(const std::string& path) {
  return parse_sensor_config(core::ConfigNode::load_file(path));
}

std::string sensor_config_to_yaml(const SensorConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << c.name;
  e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "enabled" << YAML::Value << c.has_camera;
  if (c.has_camera) {
    const auto& K = c.camera;
    e << YAML::Key << "model" << YAML::Value << "pinhole";
    e << YAML::Key << "width" << YAML::Value << K.width;
    e << YAML::Key << "height" << YAML::Value << K.height;
    e << YAML::Key << "fx" << YAML::Value << num(K.fx) << YAML::Key << "fy" << YAML::Value
      << num(K.fy);
    e << YAML::Key << "cx" << YAML::Value << num(K.cx) << YAML::Key << "cy" << YAML::Value
      << num(K.cy);
    e << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double d : K.distortion)
      e << num(d);
    e << YAML::EndSeq;
    // Only a rolling shutter writes the key: a global-shutter rig's file is as before.
    if (c.camera_rolling_shutter_readout_ns != 0)
      e << YAML::Key << "rolling_shutter_readout_ns" << YAML::Value
        << c.camera_rolling_shutter_readout_ns;
  }
  e << YAML::EndMap;
  e << YAML::Key << "extrinsics" << YAML::Value << YAML::BeginMap;
  emit_pose(e, "T_imu_lidar", c.T_imu_lidar);
  if (c.has_camera) emit_pose(e, "T_imu_camera", c.T_imu_camera);
  e << YAML::EndMap;
  const auto& N = c.imu_noise;
  e << YAML::Key << "imu" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "accel_unit" << YAML::Value << accel_unit_name(c.accel_unit);
  e << YAML::Key << "rate_hz" << YAML::Value << num(N.rate_hz);
  e << YAML::Key << "gyro_noise_density" << YAML::Value << num(N.gyro_noise_density);
  e << YAML::Key << "accel_noise_density" << YAML::Value << num(N.accel_noise_density);
  e << YAML::Key << "gyro_bias_random_walk" << YAML::Value << num(N.gyro_bias_random_walk);
  e << YAML::Key << "accel_bias_random_walk" << YAML::Value << num(N.accel_bias_random_walk);
  e << YAML::EndMap;
  e << YAML::Key << "time_offsets" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "lidar_ns" << YAML::Value << c.lidar_time_offset_ns;
  e << YAML::Key << "camera_ns" << YAML::Value << c.camera_time_offset_ns;
  e << YAML::EndMap;
  e << YAML::Key << "lidar" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "blind_range_m" << YAML::Value << num(c.lidar_blind_range_m);
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace rmgs::sensors
