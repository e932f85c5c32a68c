// Every key of a dataset YAML (config/datasets/*.yaml) changes its typed field in the
// DatasetConfig that the bag reader is opened with; every key of the shipped files is in
// the table.
#include <gtest/gtest.h>

#include <functional>
#include <set>

#include "../config_key_table.hpp"
#include "bag/dataset_config.hpp"

namespace rmgs::bag {
namespace {

using rmgs_config_test::leaf_keys;
using rmgs_config_test::read_file;
using rmgs_config_test::with_key;

const std::string kDatasets = std::string(RMGS_SOURCE_DIR) + "/config/datasets/";

struct DatasetKey {
  std::string key;
  std::string value;                                  // YAML text, not the shipped value
  std::function<bool(const DatasetConfig&)> changed;  // the field holds `value`
};

std::vector<DatasetKey> dataset_keys() {
  return {
      {"name", "other", [](const DatasetConfig& c) { return c.name == "other"; }},
      {"reorder_window_s", "0.5", [](const DatasetConfig& c) { return c.reorder_window_s == 0.5; }},
      {"lidar.topic", "/points", [](const DatasetConfig& c) { return c.lidar_topic == "/points"; }},
      {"lidar.type", "sensor_msgs/PointCloud2",
       [](const DatasetConfig& c) { return c.lidar_type == "sensor_msgs/PointCloud2"; }},
      {"lidar.time_field", "time",
       [](const DatasetConfig& c) { return c.pointcloud_time_field == "time"; }},
      {"lidar.time_unit", "us",
       [](const DatasetConfig& c) { return c.pointcloud_time_unit == "us"; }},
      {"imu.topic", "/imu", [](const DatasetConfig& c) { return c.imu_topic == "/imu"; }},
      {"imu.type", "auto", [](const DatasetConfig& c) { return c.imu_type == "auto"; }},
      {"imu.accel_unit", "mps2",
       [](const DatasetConfig& c) {
         return c.imu_accel_unit == sensors::AccelUnit::kMetersPerSecond2;
       }},
      {"camera.topic", "/cam", [](const DatasetConfig& c) { return c.camera_topic == "/cam"; }},
      {"camera.type", "sensor_msgs/Image",
       [](const DatasetConfig& c) { return c.camera_type == "sensor_msgs/Image"; }},
      {"evaluation.held_out_stamps", "stamps.txt",
       [](const DatasetConfig& c) { return c.held_out_stamps_path == "stamps.txt"; }},
      {"evaluation.held_out_every", "8",
       [](const DatasetConfig& c) { return c.held_out_every == 8; }},
  };
}

DatasetConfig parse(const std::string& yaml) {
  return parse_dataset_config(core::ConfigNode::from_string(yaml, "<test>"));
}

TEST(DatasetConfigKeys, EachKeyChangesItsField) {
  for (const char* file : {"fast_livo2_avia.yaml", "sim.yaml"}) {
    const std::string shipped = read_file(kDatasets + file);
    const DatasetConfig base = parse(shipped);
    for (const DatasetKey& k : dataset_keys()) {
      SCOPED_TRACE(std::string(file) + " " + k.key + ": " + k.value);
      EXPECT_FALSE(k.changed(base)) << "the test value must differ from the shipped one";
      EXPECT_TRUE(k.changed(parse(with_key(shipped, k.key, k.value))));
    }
  }
}

TEST(DatasetConfigKeys, EveryShippedKeyIsInTheTable) {
  std::set<std::string> table;
  for (const DatasetKey& k : dataset_keys())
    table.insert(k.key);
  for (const char* file : {"fast_livo2_avia.yaml", "sim.yaml"})
    for (const std::string& key : leaf_keys(kDatasets + file))
      EXPECT_TRUE(table.count(key)) << file << ": " << key << " has no case";
}

}  // namespace
}  // namespace rmgs::bag
