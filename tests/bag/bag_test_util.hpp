// Shared by the bag tests: FAST-LIVO2's dataset topics, per-test temporary bag paths and a
// minimal JPEG.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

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

// A JPEG header (SOI, JFIF APP0, baseline SOF0) with the given size, then EOI.
inline std::vector<std::uint8_t> fake_jpeg(std::uint16_t w, std::uint16_t h, std::uint8_t fill) {
  std::vector<std::uint8_t> d = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 'J',  'F',  'I',
                                 'F',  0x00, 0x01, 0x01, 0x00, 0x00, 0x01, 0x00, 0x01,
                                 0x00, 0x00, 0xFF, 0xC0, 0x00, 0x11, 0x08};
  d.insert(d.end(), {std::uint8_t(h >> 8), std::uint8_t(h), std::uint8_t(w >> 8), std::uint8_t(w)});
  d.insert(d.end(), {0x03, 0x01, 0x22, 0x00, 0x02, 0x11, 0x01, 0x03, 0x11, 0x01, fill, 0xFF, 0xD9});
  return d;
}

}  // namespace rmgs::bag::test
