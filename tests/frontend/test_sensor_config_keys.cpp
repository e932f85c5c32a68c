// Every key of a rig's sensors.yaml (config/sensors/avia_livo2.yaml) changes its typed field
// and, where the front-end exposes it, what the front-end runs with: the IMU noise
// (Estimator::propagation_config), the LiDAR extrinsic, clock offset and blind range
// (undistortion_config_from), the camera switch (the mode). Every key of the shipped file
// is in the table.
#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <set>

#include "../config_key_table.hpp"
#include "frontend/estimator.hpp"
#include "frontend/imu/undistortion.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::frontend {
namespace {

using rmgs_config_test::leaf_keys;
using rmgs_config_test::read_file;
using rmgs_config_test::with_key;
using sensors::SensorConfig;

const std::string kAviaRig = std::string(RMGS_SOURCE_DIR) + "/config/sensors/avia_livo2.yaml";

struct Consumers {
  const Estimator& estimator;  // livo asked for
  UndistortionConfig undistortion;
};

struct RigKey {
  std::string key;
  std::string value;  // YAML text, not the shipped value
  double want;
  std::function<double(const SensorConfig&)> field;
  // What the front-end runs with and the value it must see; none where the rig's field is
  // handed on as it is (camera intrinsics, camera extrinsic and clock, accel unit).
  std::function<double(const Consumers&)> consumer = {};
  double consumer_want = 0;
};

#define FIELD(key, v, member)                                                  \
  RigKey {                                                                     \
    key, #v, double(v), [](const SensorConfig& c) { return double(c.member); } \
  }

std::vector<RigKey> rig_keys() {
  const auto prop = [](double PropagationConfig::*m) {
    return [m](const Consumers& c) { return c.estimator.propagation_config().*m; };
  };
  auto rate = FIELD("imu.rate_hz", 400.0, imu_noise.rate_hz);
  rate.consumer = prop(&PropagationConfig::acc_cov);
  rate.consumer_want = 0.05 * 0.05 * 400;
  auto gyro = FIELD("imu.gyro_noise_density", 0.01, imu_noise.gyro_noise_density);
  gyro.consumer = prop(&PropagationConfig::gyr_cov);
  gyro.consumer_want = 0.01 * 0.01 * 200;
  auto acc = FIELD("imu.accel_noise_density", 0.02, imu_noise.accel_noise_density);
  acc.consumer = prop(&PropagationConfig::acc_cov);
  acc.consumer_want = 0.02 * 0.02 * 200;
  auto bg = FIELD("imu.gyro_bias_random_walk", 1e-3, imu_noise.gyro_bias_random_walk);
  bg.consumer = prop(&PropagationConfig::b_gyr_cov);
  bg.consumer_want = 1e-6 * 200;
  auto ba = FIELD("imu.accel_bias_random_walk", 2e-3, imu_noise.accel_bias_random_walk);
  ba.consumer = prop(&PropagationConfig::b_acc_cov);
  ba.consumer_want = 4e-6 * 200;
  auto camera = FIELD("camera.enabled", false, has_camera);
  camera.consumer = [](const Consumers& c) {
    return double(c.estimator.mode() == FrontendMode::kLivo);
  };
  camera.consumer_want = 0;  // livo falls back to lio without a camera
  auto lidar = RigKey{"extrinsics.T_imu_lidar",
                      "{translation: [0.1, 0.02326, -0.0284], rotation_wxyz: [1, 0, 0, 0]}", 0.1,
                      [](const SensorConfig& c) { return c.T_imu_lidar.translation().x(); }};
  lidar.consumer = [](const Consumers& c) { return c.undistortion.T_imu_lidar.translation().x(); };
  lidar.consumer_want = 0.1;
  auto offset = FIELD("time_offsets.lidar_ns", 1000, lidar_time_offset_ns);
  offset.consumer = [](const Consumers& c) { return double(c.undistortion.lidar_time_offset_ns); };
  offset.consumer_want = 1000;
  auto blind = FIELD("lidar.blind_range_m", 1.5, lidar_blind_range_m);
  blind.consumer = [](const Consumers& c) { return c.undistortion.blind_range_m; };
  blind.consumer_want = 1.5;
  return {
      rate,
      gyro,
      acc,
      bg,
      ba,
      camera,
      lidar,
      offset,
      blind,
      FIELD("camera.width", 320, camera.width),
      FIELD("camera.height", 256, camera.height),
      FIELD("camera.fx", 600.0, camera.fx),
      FIELD("camera.fy", 601.0, camera.fy),
      FIELD("camera.cx", 320.0, camera.cx),
      FIELD("camera.cy", 256.0, camera.cy),
      {"camera.distortion", "[-0.05, 0.1, 0, 0, 0]", -0.05,
       [](const SensorConfig& c) { return c.camera.distortion[0]; }},
      {"extrinsics.T_imu_camera",
       "{translation: [0.2, 0.04, 0.07], rotation_wxyz: [0.5, -0.5, 0.5, -0.5]}", 0.2,
       [](const SensorConfig& c) { return c.T_imu_camera.translation().x(); }},
      {"imu.accel_unit", "mps2", 1.0,
       [](const SensorConfig& c) {
         return double(c.accel_unit == sensors::AccelUnit::kMetersPerSecond2);
       }},
      FIELD("time_offsets.camera_ns", 2000, camera_time_offset_ns),
      FIELD("camera.rolling_shutter_readout_ns", 30000000, camera_rolling_shutter_readout_ns),
  };
}

SensorConfig parse(const std::string& yaml) {
  return sensors::parse_sensor_config(core::ConfigNode::from_string(yaml, "<test>"));
}

TEST(SensorConfigKeys, EachKeyReachesTheFrontEnd) {
  const std::string shipped = read_file(kAviaRig);
  const SensorConfig base = parse(shipped);
  for (const RigKey& k : rig_keys()) {
    SCOPED_TRACE(k.key + ": " + k.value);
    EXPECT_NE(k.field(base), k.want) << "the test value must differ from the shipped one";
    const SensorConfig rig = parse(with_key(shipped, k.key, k.value));
    EXPECT_DOUBLE_EQ(k.field(rig), k.want);
    if (!k.consumer) continue;
    const Estimator est(FrontendConfig{}, rig);
    const Consumers seen{est, undistortion_config_from(rig)};
    EXPECT_NEAR(k.consumer(seen), k.consumer_want, 1e-12 * std::abs(k.consumer_want));
  }
  EXPECT_EQ(parse(with_key(shipped, "name", "other")).name, "other");
}

TEST(SensorConfigKeys, EveryShippedKeyIsInTheTable) {
  std::set<std::string> table = {"name", "camera.model"};  // a label; pinhole is the only model
  for (const RigKey& k : rig_keys())
    table.insert(k.key);
  for (const std::string& key : leaf_keys(kAviaRig)) {
    // A transform's keys belong to its case.
    const std::string owner = key.substr(0, key.rfind('.'));
    EXPECT_TRUE(table.count(key) || table.count(owner)) << key << " has no case";
  }
}

}  // namespace
}  // namespace rmgs::frontend
