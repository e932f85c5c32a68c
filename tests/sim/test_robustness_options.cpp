// The generator's robustness options: IMU unit, LiDAR scan dropout, camera blackout.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include <unistd.h>

#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "core/error.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/dataset_generator.hpp"

namespace rmgs::sim {
namespace {
namespace fs = std::filesystem;

TEST(LidarDropout, DropsTheFractionDeterministically) {
  const int n = 20000;
  int dropped = 0, same = 0, same_other_seed = 0;
  for (int k = 0; k < n; ++k) {
    const bool d = lidar_scan_dropped(7, k, 0.2);
    dropped += d;
    same += d == lidar_scan_dropped(7, k, 0.2);
    same_other_seed += d == lidar_scan_dropped(8, k, 0.2);
    EXPECT_FALSE(lidar_scan_dropped(7, k, 0.0));
    EXPECT_TRUE(lidar_scan_dropped(7, k, 1.0));
  }
  EXPECT_NEAR(dropped / static_cast<double>(n), 0.2, 0.01);
  EXPECT_EQ(same, n);
  EXPECT_LT(same_other_seed, n - 1000);  // another seed drops other scans
  // Nested: a larger fraction drops a superset (the same draw per scan).
  for (int k = 0; k < 1000; ++k) {
    if (lidar_scan_dropped(7, k, 0.1)) {
      EXPECT_TRUE(lidar_scan_dropped(7, k, 0.3)) << k;
    }
  }
}

TEST(CameraBlackout, HalfOpenInterval) {
  const std::optional<CameraBlackout> b = CameraBlackout{10.0, 2.0};
  EXPECT_FALSE(in_camera_blackout(b, 9.9));
  EXPECT_TRUE(in_camera_blackout(b, 10.0));
  EXPECT_TRUE(in_camera_blackout(b, 11.9));
  EXPECT_FALSE(in_camera_blackout(b, 12.0));
  EXPECT_FALSE(in_camera_blackout(std::nullopt, 10.5));
}

TEST(RobustnessOptions, InvalidValuesAreInputErrors) {
  const SimPreset p = make_preset("small_loop");
  const auto throws = [&](const GeneratorOptions& o) {
    EXPECT_THROW(apply_overrides(p, o), core::InputError);
  };
  GeneratorOptions o;
  for (const double f : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    o.lidar_dropout = f;
    throws(o);
  }
  o = {};
  o.camera_blackout = CameraBlackout{-1.0, 2.0};
  throws(o);
  o.camera_blackout = CameraBlackout{1.0, 0.0};
  throws(o);
  o = {};
  o.accel_unit = sensors::AccelUnit::kUnknown;
  throws(o);
  o.accel_unit = sensors::AccelUnit::kMetersPerSecond2;
  EXPECT_FALSE(apply_overrides(p, o).imu.report_in_g);
  o = {};
  EXPECT_TRUE(apply_overrides(p, o).imu.report_in_g);  // the default stays g
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// One short run with all three options: 1.5 s (at rest: the trajectory's first 2.5 s).
struct RobustRun {
  fs::path dir =
      fs::path(RMGS_BINARY_DIR) / "test-sim-out" / (std::to_string(::getpid()) + "-robustness");
  GeneratorOptions options;
  GeneratorSummary summary;
  RobustRun() {
    fs::remove_all(dir);
    options.out_dir = dir.string();
    options.duration_s = 1.5;
    options.accel_unit = sensors::AccelUnit::kMetersPerSecond2;
    options.lidar_dropout = 0.3;
    options.camera_blackout = CameraBlackout{0.5, 0.5};
    summary = generate_dataset(make_preset("small_loop"), options);
  }
  ~RobustRun() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const RobustRun& robust_run() {
  static const RobustRun r;
  return r;
}

TEST(RobustnessOptions, BagHasTheDroppedScansBlackoutAndUnit) {
  const RobustRun& r = robust_run();
  const SimPreset p = make_preset("small_loop");
  std::set<std::int64_t> want_scans;
  for (std::int64_t k = 0; k < 15; ++k) {
    if (!lidar_scan_dropped(p.seed, k, 0.3)) want_scans.insert(k);
  }
  ASSERT_GT(want_scans.size(), 0u);
  ASSERT_LT(want_scans.size(), 15u);  // seed 1 drops some of the 15 scans
  EXPECT_EQ(r.summary.lidar_messages, want_scans.size());
  EXPECT_EQ(r.summary.lidar_scans_dropped, 15 - want_scans.size());
  EXPECT_EQ(r.summary.image_messages, 10u);  // 0.5, 0.6, ..., 0.9 s blacked out
  EXPECT_EQ(r.summary.images_blacked_out, 5u);

  const bag::DatasetConfig d = bag::load_dataset_config((r.dir / "dataset.yaml").string());
  EXPECT_EQ(d.imu_accel_unit, sensors::AccelUnit::kMetersPerSecond2);
  EXPECT_EQ(sensors::load_sensor_config((r.dir / "sensors.yaml").string()).accel_unit,
            sensors::AccelUnit::kMetersPerSecond2);
  bag::BagReader reader((r.dir / "small_loop.bag").string(), d);
  std::set<std::int64_t> scans;
  std::size_t imu = 0;
  double norm_sum = 0;
  while (auto packet = reader.next()) {
    if (const auto* s = std::get_if<sensors::ImuSample>(&*packet)) {
      norm_sum += s->accel.norm();
      ++imu;
    } else if (const auto* s = std::get_if<sensors::LidarScan>(&*packet)) {
      scans.insert((s->stamp - p.start_stamp_ns) / 100'000'000);
    } else if (const auto* s = std::get_if<sensors::CameraImage>(&*packet)) {
      const double t = 1e-9 * static_cast<double>(s->stamp - p.start_stamp_ns);
      EXPECT_FALSE(t >= 0.5 - 1e-9 && t < 1.0 - 1e-9) << "image at " << t << " s";
    }
  }
  EXPECT_EQ(scans, want_scans);
  ASSERT_EQ(imu, 301u);
  // At rest the specific force is gravity: 9.81 m/s², not 1 g.
  EXPECT_NEAR(norm_sum / static_cast<double>(imu), sensors::kStandardGravity, 0.05);
}

TEST(RobustnessOptions, ManifestRecordsThem) {
  const RobustRun& r = robust_run();
  const nlohmann::json m = nlohmann::json::parse(read_file(r.dir / "manifest.json"));
  const nlohmann::json& rb = m.at("robustness");
  EXPECT_EQ(rb.at("accel_unit"), "mps2");
  EXPECT_DOUBLE_EQ(rb.at("lidar_dropout").get<double>(), 0.3);
  EXPECT_EQ(rb.at("lidar_scans_dropped").get<std::uint64_t>(), r.summary.lidar_scans_dropped);
  EXPECT_DOUBLE_EQ(rb.at("camera_blackout").at("start_s").get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(rb.at("camera_blackout").at("duration_s").get<double>(), 0.5);
  EXPECT_EQ(rb.at("images_blacked_out"), 5);
  EXPECT_FALSE(m.at("imu").at("report_in_g").get<bool>());
  EXPECT_EQ(m.at("counts").at("lidar").get<std::uint64_t>(), r.summary.lidar_messages);
}

}  // namespace
}  // namespace rmgs::sim
