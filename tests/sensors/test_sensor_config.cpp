#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "sensors/proto_conversion.hpp"
#include "sensors/sensor_config.hpp"

using namespace rmgs;
using sensors::SensorConfig;

namespace {

SensorConfig sample_config() {
  SensorConfig c;
  c.name = "rig";
  c.camera = {640, 512, 646.785, 646.66, 313.2, 261.3, {-0.1, 0.01, 0.001, -0.002, 0.0}};
  c.T_imu_lidar = core::SE3(core::SO3::exp({0.01, -0.02, 0.03}), {0.04165, 0.02326, -0.0284});
  c.T_imu_camera = core::SE3(core::SO3::exp({-1.2, 1.2, -1.2}), {0.1, -0.02, 0.05});
  c.imu_noise = {0.01, 0.1, 1e-5, 1e-4, 200};
  c.accel_unit = sensors::AccelUnit::kG;
  c.lidar_time_offset_ns = 1500;
  c.camera_time_offset_ns = -2500;
  c.lidar_blind_range_m = 0.5;
  return c;
}

void expect_same(const SensorConfig& a, const SensorConfig& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.has_camera, b.has_camera);
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_DOUBLE_EQ(a.camera.fx, b.camera.fx);
  EXPECT_DOUBLE_EQ(a.camera.cy, b.camera.cy);
  for (int i = 0; i < 5; ++i)
    EXPECT_DOUBLE_EQ(a.camera.distortion[i], b.camera.distortion[i]);
  EXPECT_LT((a.T_imu_lidar.matrix() - b.T_imu_lidar.matrix()).norm(), 1e-15);
  EXPECT_LT((a.T_imu_camera.matrix() - b.T_imu_camera.matrix()).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(a.imu_noise.accel_noise_density, b.imu_noise.accel_noise_density);
  EXPECT_DOUBLE_EQ(a.imu_noise.gyro_bias_random_walk, b.imu_noise.gyro_bias_random_walk);
  EXPECT_EQ(a.accel_unit, b.accel_unit);
  EXPECT_EQ(a.lidar_time_offset_ns, b.lidar_time_offset_ns);
  EXPECT_EQ(a.camera_time_offset_ns, b.camera_time_offset_ns);
  EXPECT_DOUBLE_EQ(a.lidar_blind_range_m, b.lidar_blind_range_m);
}

std::string error_of(const std::string& yaml) {
  try {
    sensors::parse_sensor_config(core::ConfigNode::from_string(yaml, "rig.yaml"));
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kMinimal = R"(
camera: {width: 640, height: 512, fx: 600, fy: 600, cx: 320, cy: 256}
extrinsics:
  T_imu_lidar: {translation: [0, 0, 0], rotation_wxyz: [1, 0, 0, 0]}
  T_imu_camera: {matrix: [0, 0, 1, 0.1,  -1, 0, 0, 0,  0, -1, 0, 0,  0, 0, 0, 1]}
imu: {accel_unit: g}
)";

}  // namespace

TEST(SensorConfig, YamlRoundTripIsExact) {
  const SensorConfig c = sample_config();
  const std::string yaml = sensors::sensor_config_to_yaml(c);
  expect_same(c, sensors::parse_sensor_config(core::ConfigNode::from_string(yaml, "rt.yaml")));
}

// The readout is written only for a rolling shutter (a global-shutter file is as before),
// reads back exactly, and a negative or over-a-second one is an error naming the key.
TEST(SensorConfig, RollingShutterReadoutRoundTripsAndIsValidated) {
  SensorConfig c = sample_config();
  EXPECT_EQ(sensors::sensor_config_to_yaml(c).find("rolling_shutter"), std::string::npos);
  c.camera_rolling_shutter_readout_ns = 29'500'000;
  const std::string yaml = sensors::sensor_config_to_yaml(c);
  EXPECT_NE(yaml.find("rolling_shutter_readout_ns: 29500000"), std::string::npos);
  EXPECT_EQ(sensors::parse_sensor_config(core::ConfigNode::from_string(yaml, "rt.yaml"))
                .camera_rolling_shutter_readout_ns,
            29'500'000);
  std::string y = kMinimal;
  const std::size_t at = y.find("fx: 600, ");
  ASSERT_NE(at, std::string::npos);
  for (const char* bad :
       {"rolling_shutter_readout_ns: -1, ", "rolling_shutter_readout_ns: 2000000000, "}) {
    std::string b = y;
    b.insert(at, bad);
    EXPECT_NE(error_of(b).find("'camera.rolling_shutter_readout_ns'"), std::string::npos) << bad;
  }
}

TEST(SensorConfig, ProtoRoundTripIsExact) {
  const SensorConfig c = sample_config();
  expect_same(c, sensors::from_proto(sensors::to_proto(c)));
}

TEST(SensorConfig, MinimalFileTakesDefaultsAndMatrixForm) {
  const SensorConfig c =
      sensors::parse_sensor_config(core::ConfigNode::from_string(kMinimal, "m.yaml"));
  EXPECT_EQ(c.accel_unit, sensors::AccelUnit::kG);
  EXPECT_DOUBLE_EQ(c.lidar_blind_range_m, 0.8);
  // Camera z (forward) is IMU x.
  EXPECT_LT((c.T_imu_camera.rotation() * core::Vec3(0, 0, 1) - core::Vec3(1, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(c.T_imu_camera.translation().x(), 0.1, 1e-15);
}

TEST(SensorConfig, ErrorsNameTheKey) {
  std::string y = kMinimal;
  EXPECT_NE(error_of(y + "bogus: 1\n").find("'bogus'"), std::string::npos);
  EXPECT_NE(error_of(y + "lidar: {blind_range_m: -2}\n").find("'lidar.blind_range_m'"),
            std::string::npos);
  std::string bad_q = y;
  bad_q.replace(bad_q.find("[1, 0, 0, 0]"), 12, "[2, 0, 0, 0]");
  EXPECT_NE(error_of(bad_q).find("rotation_wxyz"), std::string::npos);
  std::string bad_r = y;
  bad_r.replace(bad_r.find("0, 0, 1, 0.1"), 12, "0, 0, 2, 0.1");
  EXPECT_NE(error_of(bad_r).find("not a rotation"), std::string::npos);
  std::string no_fx = y;
  no_fx.replace(no_fx.find("fx: 600, "), 9, "");
  EXPECT_NE(error_of(no_fx).find("'camera.fx'"), std::string::npos);
  std::string bad_unit = y;
  bad_unit.replace(bad_unit.find("accel_unit: g"), 13, "accel_unit: furlongs");
  EXPECT_NE(error_of(bad_unit).find("'imu.accel_unit'"), std::string::npos);
}

TEST(SensorConfig, ProtoValidationNamesTheField) {
  auto p = sensors::to_proto(sample_config());
  p.mutable_t_imu_lidar()->mutable_rotation()->set_w(5);
  try {
    sensors::from_proto(p);
    FAIL() << "expected an error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("T_imu_lidar"), std::string::npos) << e.what();
  }
  auto q = sensors::to_proto(sample_config());
  q.mutable_camera()->set_fx(-1);
  EXPECT_THROW(sensors::from_proto(q), core::InputError);
}

// The IMU noise keys are densities: a file without them gets FAST-LIVO2 Avia's filter values
// (per-sample variances at 200 Hz) as densities, sqrt(variance / 200); a zero white-noise
// density (a perfect IMU) is refused, in YAML and on the wire.
TEST(SensorConfig, ImuNoiseIsDensities) {
  const SensorConfig c =
      sensors::parse_sensor_config(core::ConfigNode::from_string(kMinimal, "m.yaml"));
  EXPECT_NEAR(c.imu_noise.accel_noise_density, std::sqrt(0.5 / 200), 1e-9);
  EXPECT_NEAR(c.imu_noise.gyro_noise_density, std::sqrt(0.3 / 200), 1e-9);
  EXPECT_NEAR(c.imu_noise.accel_bias_random_walk, std::sqrt(1e-4 / 200), 1e-9);
  EXPECT_NEAR(c.imu_noise.gyro_bias_random_walk, std::sqrt(1e-4 / 200), 1e-9);
  const std::string avia = std::string(RMGS_SOURCE_DIR) + "/config/sensors/avia_livo2.yaml";
  const SensorConfig a = sensors::load_sensor_config(avia);
  EXPECT_NEAR(a.imu_noise.accel_noise_density, 0.05, 1e-6);
  EXPECT_NEAR(a.imu_noise.gyro_noise_density, 0.0387, 1e-4);
  std::string zero = kMinimal;
  zero.replace(zero.find("accel_unit: g"), 13, "accel_unit: g, accel_noise_density: 0");
  EXPECT_NE(error_of(zero).find("'imu.accel_noise_density'"), std::string::npos);

  auto p = sensors::to_proto(sample_config());
  p.clear_imu_noise();  // a client that sends no noise gets the loader's defaults, not zeros
  EXPECT_DOUBLE_EQ(sensors::from_proto(p).imu_noise.accel_noise_density,
                   sensors::ImuNoise{}.accel_noise_density);
  p.mutable_imu_noise()->set_gyro_noise_density(0.01);  // accel density left at 0
  EXPECT_THROW(sensors::from_proto(p), core::InputError);
}

TEST(SensorConfig, ShippedConfigsLoad) {
  for (const char* f : {"config/sensors/avia_livo2.yaml"}) {
    const std::string path = std::string(RMGS_SOURCE_DIR) + "/" + f;
    EXPECT_NO_THROW(sensors::load_sensor_config(path)) << path;
  }
}
