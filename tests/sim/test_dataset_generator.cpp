#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <unistd.h>

#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "core/error.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/dataset_generator.hpp"

namespace rmgs::sim {
namespace {
namespace fs = std::filesystem;

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);)
    out.push_back(l);
  return out;
}

// Per process: ctest -j runs the tests of this file in parallel processes.
fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::path(RMGS_BINARY_DIR) / "test-sim-out" / (std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  return d;
}

const std::vector<std::string> kFiles = {"small_loop.bag", "groundtruth.tum", "sensors.yaml",
                                         "dataset.yaml",   "held_out.txt",    "manifest.json"};

// Two short runs with the same seed (and one with another), shared by the tests below.
struct Runs {
  fs::path a = temp_dir("a"), b = temp_dir("b"), c = temp_dir("c");
  GeneratorSummary sa, sb, sc;
  Runs() {
    const SimPreset preset = make_preset("small_loop");
    GeneratorOptions o;
    o.duration_s = 2.5;
    o.out_dir = a.string();
    sa = generate_dataset(preset, o);
    o.out_dir = b.string();
    sb = generate_dataset(preset, o);
    o.out_dir = c.string();
    o.seed = 99;
    o.camera = false;
    sc = generate_dataset(preset, o);
  }
  ~Runs() {
    std::error_code ec;
    for (const auto& d : {a, b, c})
      fs::remove_all(d, ec);
  }
};

const Runs& runs() {
  static const Runs r;
  return r;
}

TEST(DatasetGenerator, SameSeedGivesIdenticalFiles) {
  const Runs& r = runs();
  for (const auto& f : kFiles) {
    ASSERT_TRUE(fs::exists(r.a / f)) << f;
    EXPECT_EQ(read_file(r.a / f), read_file(r.b / f)) << f << " differs between runs";
  }
  EXPECT_NE(read_file(r.a / "small_loop.bag"), read_file(r.c / "small_loop.bag"));
}

TEST(DatasetGenerator, CountsAndHeldOutImages) {
  const Runs& r = runs();
  EXPECT_EQ(r.sa.imu_messages, 501u);  // 2.5 s at 200 Hz, both ends included
  EXPECT_EQ(r.sa.lidar_messages, 25u);
  EXPECT_EQ(r.sa.image_messages, 25u);
  EXPECT_EQ(r.sc.image_messages, 0u);
  const SimPreset p = make_preset("small_loop");
  const std::vector<std::string> held = lines(read_file(r.a / "held_out.txt"));
  ASSERT_EQ(held.size(), 3u);  // images 7, 15, 23: every 8th
  for (std::size_t i = 0; i < held.size(); ++i)
    EXPECT_EQ(held[i], std::to_string(p.start_stamp_ns + (8 * i + 7) * 100'000'000LL));
  const std::vector<std::string> gt = lines(read_file(r.a / "groundtruth.tum"));
  ASSERT_EQ(gt.size(), 501u);
  EXPECT_EQ(gt[0],
            "1700000000.000000000 0.000000 0.000000 0.000000 0.000000000 0.000000000 "
            "0.000000000 1.000000000");
  EXPECT_EQ(gt[1].substr(0, 21), "1700000000.005000000 ");
}

TEST(DatasetGenerator, BagReadsBackInStampOrder) {
  const Runs& r = runs();
  bag::BagReader reader((r.a / "small_loop.bag").string(), sim_dataset_config());
  std::size_t imu = 0, lidar = 0, images = 0;
  sensors::TimeNs last = 0;
  while (auto p = reader.next()) {
    const sensors::TimeNs t = sensors::packet_stamp(*p);
    EXPECT_GE(t, last);
    last = t;
    if (const auto* s = std::get_if<sensors::ImuSample>(&*p)) {
      ++imu;
      EXPECT_EQ(s->unit, sensors::AccelUnit::kG);
      if (imu == 1) {
        EXPECT_NEAR(s->accel.z(), 1.0, 0.02);  // static: +1 g up
      }
    } else if (const auto* s = std::get_if<sensors::LidarScan>(&*p)) {
      ++lidar;
      EXPECT_GT(s->points.size(), 10000u);
    } else if (const auto* s = std::get_if<sensors::CameraImage>(&*p)) {
      ++images;
      EXPECT_EQ(s->width, 640u);
      EXPECT_EQ(s->height, 512u);
    }
  }
  EXPECT_EQ(imu, 501u);
  EXPECT_EQ(lidar, 25u);
  EXPECT_EQ(images, 25u);
}

TEST(DatasetGenerator, ManifestSensorsAndDatasetLoadBack) {
  const Runs& r = runs();
  const nlohmann::json m = nlohmann::json::parse(read_file(r.a / "manifest.json"));
  EXPECT_EQ(m.at("preset"), "small_loop");
  EXPECT_EQ(m.at("seed"), 1);
  EXPECT_EQ(m.at("generator"), kGeneratorVersion);
  EXPECT_EQ(m.at("files").at("bag"), "small_loop.bag");
  EXPECT_EQ(m.at("counts").at("imu"), 501);
  EXPECT_DOUBLE_EQ(m.at("duration_s").get<double>(), 2.5);
  EXPECT_GE(m.at("path_length_m").get<double>(), 0.0);
  EXPECT_EQ(m.at("files").at("bag_bytes").get<std::uint64_t>(),
            fs::file_size(r.a / "small_loop.bag"));
  // Default options and a preset without corridors: neither section is written.
  EXPECT_FALSE(m.contains("robustness"));
  EXPECT_FALSE(m.at("scene").contains("corridors"));

  const sensors::SensorConfig s = sensors::load_sensor_config((r.a / "sensors.yaml").string());
  const sensors::SensorConfig want = make_sensor_config(make_preset("small_loop"), true);
  EXPECT_EQ(s.camera.width, 640u);
  EXPECT_NEAR(s.camera.fx, want.camera.fx, 1e-9);
  EXPECT_NEAR(s.camera.distortion[0], want.camera.distortion[0], 1e-12);
  EXPECT_EQ(s.accel_unit, sensors::AccelUnit::kG);
  EXPECT_NEAR(s.imu_noise.gyro_noise_density, want.imu_noise.gyro_noise_density, 1e-15);
  EXPECT_LT((s.T_imu_lidar.translation() - want.T_imu_lidar.translation()).norm(), 1e-12);
  EXPECT_LT(s.T_imu_camera.rotation().boxminus(want.T_imu_camera.rotation()).norm(), 1e-9);
  // Camera z looks along IMU x (forward), camera y along IMU -z (down).
  const Eigen::Matrix3d R = s.T_imu_camera.rotation().matrix();
  EXPECT_GT(R.col(2).x(), 0.99);
  EXPECT_GT(-R.col(1).z(), 0.99);
  EXPECT_FALSE(sensors::load_sensor_config((r.c / "sensors.yaml").string()).has_camera);
  // Without images the dataset declares no camera topic, and the bag opens with it (a
  // declared topic that is not in the bag is refused).
  const bag::DatasetConfig no_camera = bag::load_dataset_config((r.c / "dataset.yaml").string());
  EXPECT_TRUE(no_camera.camera_topic.empty());
  EXPECT_NO_THROW(bag::BagReader((r.c / "small_loop.bag").string(), no_camera));

  const bag::DatasetConfig d = bag::load_dataset_config((r.a / "dataset.yaml").string());
  EXPECT_EQ(d.lidar_topic, "/livox/lidar");
  EXPECT_EQ(d.imu_topic, "/livox/imu");
  EXPECT_EQ(d.camera_topic, "/left_camera/image/compressed");
  EXPECT_EQ(d.imu_accel_unit, sensors::AccelUnit::kG);
  // The same topics as the repository's sim dataset config.
  const fs::path repo_cfg = fs::path(RMGS_SOURCE_DIR) / "config/datasets/sim.yaml";
  if (fs::exists(repo_cfg)) {
    const bag::DatasetConfig c = bag::load_dataset_config(repo_cfg.string());
    EXPECT_EQ(c.lidar_topic, d.lidar_topic);
    EXPECT_EQ(c.imu_topic, d.imu_topic);
    EXPECT_EQ(c.camera_topic, d.camera_topic);
    EXPECT_EQ(c.imu_accel_unit, d.imu_accel_unit);
  }
}

TEST(DatasetGenerator, DatasetYamlDeclaresTheHeldOutImagesAndTheReaderMarksThem) {
  const Runs& r = runs();
  const bag::DatasetConfig d = bag::load_dataset_config((r.a / "dataset.yaml").string());
  EXPECT_EQ(fs::path(d.held_out_stamps_path), fs::absolute(r.a / "held_out.txt"));
  EXPECT_EQ(d.held_out_every, 0);
  ASSERT_EQ(d.held_out_stamps.size(), 3u);
  bag::BagReader reader((r.a / "small_loop.bag").string(), d);
  std::vector<bool> held;
  while (auto p = reader.next()) {
    if (const auto* img = std::get_if<sensors::CameraImage>(&*p)) held.push_back(img->held_out);
  }
  ASSERT_EQ(held.size(), 25u);
  for (std::size_t i = 0; i < held.size(); ++i)
    EXPECT_EQ(held[i], (i + 1) % 8 == 0) << "image " << i;  // the camera's held_out_every
  EXPECT_EQ(reader.held_out_images(), r.sa.held_out_images);
  const nlohmann::json m = nlohmann::json::parse(read_file(r.a / "manifest.json"));
  EXPECT_EQ(m.at("counts").at("held_out_images").get<std::uint64_t>(), reader.held_out_images());
  EXPECT_EQ(m.at("files").at("held_out"), "held_out.txt");
  // Without a camera the file is empty and still declared: nothing is held out.
  const bag::DatasetConfig dc = bag::load_dataset_config((r.c / "dataset.yaml").string());
  EXPECT_FALSE(dc.held_out_stamps_path.empty());
  EXPECT_TRUE(dc.held_out_stamps.empty());
}

TEST(DatasetGenerator, ClearErrors) {
  try {
    make_preset("nope");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("nope"), std::string::npos);
    EXPECT_NE(msg.find("small_loop"), std::string::npos);
    EXPECT_NE(msg.find("long_drive"), std::string::npos);
  }
  // A regular file where the directory should be.
  const fs::path file = temp_dir("not-a-dir");
  fs::create_directories(file.parent_path());
  std::ofstream(file) << "x";
  GeneratorOptions o;
  o.out_dir = (file / "sub").string();
  o.duration_s = 0.5;
  EXPECT_THROW(generate_dataset(make_preset("small_loop"), o), core::InputError);
  o.out_dir = temp_dir("bad-duration").string();
  o.duration_s = -1;
  EXPECT_THROW(generate_dataset(make_preset("small_loop"), o), core::InputError);
  std::error_code ec;
  fs::remove_all(file, ec);
  fs::remove_all(o.out_dir, ec);
}

}  // namespace
}  // namespace rmgs::sim
