// Shared by the bag tests: FAST-LIVO2's dataset topics and per-test temporary bag paths.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "bag/dataset_config.hpp"

namespace rmgs::bag::test {

// FAST-LIVO2's topics, IMU acceleration in g (as config/datasets/fast_livo2_avia.yaml).
inline DatasetConfig livo2_dataset() {
  DatasetConfig d;
  d.name = "test";
  d.lidar_topic = "/livox/lidar";
  d.imu_topic = "/livox/imu";
  d.camera_topic = "/left_camera/image/compressed";
  d.imu_accel_unit = sensors::AccelUnit::kG;
  return d;
}

// A path under the temp dir named after the running test, so tests never share files.
inline std::filesystem::path temp_bag(const std::string& stem) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::temp_directory_path() / "rmgs_test_bag";
  std::filesystem::create_directories(dir);
  std::string name = std::string(info->test_suite_name()) + "_" + info->name() + "_" + stem;
  for (char& c : name)
    if (c == '/') c = '_';
  return dir / name;
}

}  // namespace rmgs::bag::test
