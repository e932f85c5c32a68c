// Dataset configs: the shipped files, the schema's validation, and the YAML round trip.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "bag/dataset_config.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kDatasets = fs::path(RMGS_SOURCE_DIR) / "config/datasets";

DatasetConfig parse(const std::string& yaml) {
  return parse_dataset_config(core::ConfigNode::from_string(yaml, "test.yaml"));
}

std::string error_of(const std::string& yaml) {
  try {
    parse(yaml);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(DatasetConfig, FastLivo2Avia) {
  const auto c = load_dataset_config((kDatasets / "fast_livo2_avia.yaml").string());
  EXPECT_EQ(c.name, "fast_livo2_avia");
  EXPECT_EQ(c.lidar_topic, "/livox/lidar");
  EXPECT_EQ(c.lidar_type, kCustomMsgType);
  EXPECT_EQ(c.imu_topic, "/livox/imu");
  EXPECT_EQ(c.imu_type, kImuType);
  EXPECT_EQ(c.imu_accel_unit, sensors::AccelUnit::kG);
  EXPECT_EQ(c.camera_topic, "/left_camera/image/compressed");
  EXPECT_EQ(c.camera_type, kCompressedImageType);
}

TEST(DatasetConfig, SimUsesTheFastLivo2TopicsAndTypes) {
  const auto sim = load_dataset_config((kDatasets / "sim.yaml").string());
  const auto livo = load_dataset_config((kDatasets / "fast_livo2_avia.yaml").string());
  EXPECT_EQ(sim.name, "sim");
  EXPECT_EQ(sim.lidar_topic, livo.lidar_topic);
  EXPECT_EQ(sim.lidar_type, livo.lidar_type);
  EXPECT_EQ(sim.imu_topic, livo.imu_topic);
  EXPECT_EQ(sim.imu_type, livo.imu_type);
  EXPECT_EQ(sim.imu_accel_unit, sensors::AccelUnit::kG);
  EXPECT_EQ(sim.camera_topic, livo.camera_topic);
  EXPECT_EQ(sim.camera_type, livo.camera_type);
}

TEST(DatasetConfig, DefaultsAndAbsentSections) {
  const auto c = parse("imu: {topic: /imu}\n");
  EXPECT_EQ(c.imu_topic, "/imu");
  EXPECT_EQ(c.imu_type, "auto");
  EXPECT_EQ(c.imu_accel_unit, sensors::AccelUnit::kUnknown);
  EXPECT_TRUE(c.lidar_topic.empty());
  EXPECT_TRUE(c.camera_topic.empty());
  EXPECT_EQ(c.pointcloud_time_field, "auto");
  EXPECT_EQ(c.pointcloud_time_unit, "auto");
}

TEST(DatasetConfig, ErrorsNameKeyAndFile) {
  EXPECT_THAT(error_of("imu: {topic: /imu, acel_unit: g}\n"), HasSubstr("'imu.acel_unit'"));
  EXPECT_THAT(error_of("imu: {topic: /imu}\nlidars: {}\n"), HasSubstr("unknown key 'lidars'"));
  EXPECT_THAT(error_of("imu: {topic: /imu, accel_unit: G}\n"), HasSubstr("key 'imu.accel_unit'"));
  EXPECT_THAT(error_of("lidar: {topic: /l, type: sensor_msgs/LaserScan}\n"),
              HasSubstr("key 'lidar.type'"));
  EXPECT_THAT(error_of("lidar: {topic: /l, time_unit: minutes}\n"),
              HasSubstr("key 'lidar.time_unit'"));
  EXPECT_THAT(error_of("camera: {type: sensor_msgs/Image}\n"), HasSubstr("key 'camera.topic'"));
  EXPECT_THAT(error_of("camera: {topic: image_raw}\n"), HasSubstr("must be an absolute ROS name"));
  EXPECT_THAT(error_of("name: x\n"), HasSubstr("no topic given"));
  EXPECT_THAT(error_of("imu: {topic: /a}\ncamera: {topic: /a}\n"), HasSubstr("share one topic"));
  EXPECT_THAT(error_of("imu: {topic: /imu, accel_unit: g}\nextra: 1\n"), HasSubstr("test.yaml"));
}

TEST(DatasetConfig, YamlRoundTrip) {
  DatasetConfig c;
  c.name = "ouster";
  c.lidar_topic = "/os/points";
  c.lidar_type = kPointCloud2Type;
  c.pointcloud_time_field = "t";
  c.pointcloud_time_unit = "ns";
  c.imu_topic = "/os/imu";
  c.imu_accel_unit = sensors::AccelUnit::kMetersPerSecond2;
  const auto back = parse(dataset_config_to_yaml(c));
  EXPECT_EQ(back.name, c.name);
  EXPECT_EQ(back.lidar_topic, c.lidar_topic);
  EXPECT_EQ(back.lidar_type, c.lidar_type);
  EXPECT_EQ(back.pointcloud_time_field, c.pointcloud_time_field);
  EXPECT_EQ(back.pointcloud_time_unit, c.pointcloud_time_unit);
  EXPECT_EQ(back.imu_topic, c.imu_topic);
  EXPECT_EQ(back.imu_type, c.imu_type);
  EXPECT_EQ(back.imu_accel_unit, c.imu_accel_unit);
  EXPECT_TRUE(back.camera_topic.empty());
}

}  // namespace
}  // namespace rmgs::bag
