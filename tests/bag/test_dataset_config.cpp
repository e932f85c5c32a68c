// Dataset configs: the shipped files, the schema's validation, and the YAML round trip.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bag/dataset_config.hpp"
#include "bag_test_util.hpp"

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

// A fresh per-test folder (under the temp dir, named after the test).
fs::path temp_dir() {
  const fs::path d = test::temp_bag("dir");
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

std::string load_error_of(const fs::path& yaml) {
  try {
    load_dataset_config(yaml.string());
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

TEST(DatasetConfig, EvaluationSectionParsesAndIsOffByDefault) {
  const auto off = parse("imu: {topic: /imu}\n");
  EXPECT_TRUE(off.held_out_stamps_path.empty());
  EXPECT_EQ(off.held_out_every, 0);
  EXPECT_TRUE(off.held_out_stamps.empty());
  const auto c = parse(
      "camera: {topic: /cam}\n"
      "evaluation: {held_out_stamps: eval/held_out.txt, held_out_every: 8}\n");
  EXPECT_EQ(c.held_out_stamps_path, "eval/held_out.txt");  // no file: kept as given
  EXPECT_EQ(c.held_out_every, 8);
  EXPECT_TRUE(c.held_out_stamps.empty());  // parse only; load_dataset_config reads the file
  EXPECT_EQ(parse("camera: {topic: /cam}\nevaluation: {held_out_every: 100000}\n").held_out_every,
            100000);
  EXPECT_EQ(parse("camera: {topic: /cam}\nevaluation: {}\n").held_out_every, 0);
}

TEST(DatasetConfig, EvaluationErrorsNameTheKey) {
  const std::string cam = "camera: {topic: /cam}\n";
  EXPECT_THAT(error_of(cam + "evaluation: {held_out_evry: 4}\n"),
              HasSubstr("'evaluation.held_out_evry'"));
  EXPECT_THAT(error_of(cam + "evaluation: {held_out_every: -1}\n"),
              HasSubstr("key 'evaluation.held_out_every'"));
  EXPECT_THAT(error_of(cam + "evaluation: {held_out_every: 100001}\n"),
              HasSubstr("key 'evaluation.held_out_every'"));
  EXPECT_THAT(error_of(cam + "evaluation: {held_out_every: 2.5}\n"),
              HasSubstr("key 'evaluation.held_out_every'"));
  EXPECT_THAT(error_of(cam + "evaluation: {held_out_stamps: [a, b]}\n"),
              HasSubstr("key 'evaluation.held_out_stamps'"));
  EXPECT_THAT(error_of(cam + "evaluation: 3\n"), HasSubstr("key 'evaluation'"));
}

TEST(DatasetConfig, EvaluationYamlRoundTrip) {
  DatasetConfig c;
  c.camera_topic = "/cam";
  c.held_out_stamps_path = "sub dir/held_out.txt";
  c.held_out_every = 12;
  const std::string yaml = dataset_config_to_yaml(c);
  EXPECT_THAT(yaml, HasSubstr("evaluation:"));
  const auto back = parse(yaml);
  EXPECT_EQ(back.held_out_stamps_path, c.held_out_stamps_path);
  EXPECT_EQ(back.held_out_every, c.held_out_every);
  // Either rule alone; neither: no section.
  c.held_out_every = 0;
  EXPECT_EQ(parse(dataset_config_to_yaml(c)).held_out_stamps_path, c.held_out_stamps_path);
  EXPECT_EQ(parse(dataset_config_to_yaml(c)).held_out_every, 0);
  c.held_out_stamps_path.clear();
  EXPECT_THAT(dataset_config_to_yaml(c), ::testing::Not(HasSubstr("evaluation")));
  c.held_out_every = 3;
  EXPECT_EQ(parse(dataset_config_to_yaml(c)).held_out_every, 3);
  EXPECT_TRUE(parse(dataset_config_to_yaml(c)).held_out_stamps_path.empty());
}

TEST(DatasetConfig, LoadResolvesTheStampsFileAgainstTheYamlFolder) {
  const fs::path dir = temp_dir();
  fs::create_directories(dir / "eval");
  write_text(dir / "eval" / "held_out.txt",
             "# held-out image stamps (ns)\n"
             "1700000000700000000\n"
             "\n"
             "  1700000000300000000  # trailing comment\r\n"
             "1700000000700000000\n"  // a duplicate
             "\t1700000001500000000\n");
  write_text(dir / "dataset.yaml",
             "camera: {topic: /cam}\nevaluation:\n  held_out_stamps: eval/held_out.txt\n"
             "  held_out_every: 4\n");
  const auto c = load_dataset_config((dir / "dataset.yaml").string());
  EXPECT_EQ(fs::path(c.held_out_stamps_path), fs::absolute(dir / "eval" / "held_out.txt"));
  EXPECT_TRUE(fs::path(c.held_out_stamps_path).is_absolute());
  EXPECT_EQ(c.held_out_every, 4);
  EXPECT_EQ(c.held_out_stamps, (std::vector<core::TimeNs>{1700000000300000000, 1700000000700000000,
                                                          1700000001500000000}));
  // Written back (the resolved path) and loaded from elsewhere: the same values.
  const fs::path other = dir / "other";
  fs::create_directories(other);
  write_text(other / "dataset.yaml", dataset_config_to_yaml(c));
  const auto back = load_dataset_config((other / "dataset.yaml").string());
  EXPECT_EQ(back.held_out_stamps_path, c.held_out_stamps_path);
  EXPECT_EQ(back.held_out_every, c.held_out_every);
  EXPECT_EQ(back.held_out_stamps, c.held_out_stamps);
  // An empty stamps file is valid: no stamps.
  write_text(dir / "eval" / "held_out.txt", "");
  EXPECT_TRUE(load_dataset_config((dir / "dataset.yaml").string()).held_out_stamps.empty());
}

TEST(DatasetConfig, BadStampsFileIsAnErrorNamingFileAndLine) {
  const fs::path dir = temp_dir();
  const fs::path stamps = dir / "held_out.txt";
  write_text(dir / "dataset.yaml",
             "camera: {topic: /cam}\nevaluation: {held_out_stamps: held_out.txt}\n");
  // Missing file.
  std::string e = load_error_of(dir / "dataset.yaml");
  EXPECT_THAT(e, HasSubstr("key 'evaluation.held_out_stamps'"));
  EXPECT_THAT(e, HasSubstr("held_out.txt"));
  EXPECT_THAT(e, HasSubstr("cannot be opened"));
  // Garbage on line 3 (seconds, not ns), and other bad lines.
  for (const auto& [text, line] : std::vector<std::pair<std::string, std::string>>{
           {"# stamps\n1700000000000000000\n1700000000.5\n", "line 3"},
           {"abc\n", "line 1"},
           {"12 34\n", "line 1"},
           {"1\n-5\n", "line 2"},
           {"99999999999999999999999\n", "line 1"}}) {
    write_text(stamps, text);
    e = load_error_of(dir / "dataset.yaml");
    EXPECT_THAT(e, HasSubstr("key 'evaluation.held_out_stamps'")) << text;
    EXPECT_THAT(e, HasSubstr(stamps.string() + " " + line)) << text;
    try {
      load_held_out_stamps(stamps.string());
      ADD_FAILURE() << "no error for " << text;
    } catch (const core::InputError& err) {
      EXPECT_THAT(err.what(), HasSubstr(stamps.string() + " " + line)) << text;
      EXPECT_THAT(err.what(), HasSubstr("not an image stamp")) << text;
    }
  }
  EXPECT_THROW(load_held_out_stamps((dir / "nope.txt").string()), core::InputError);
  EXPECT_THROW(load_held_out_stamps(dir.string()), core::InputError);  // a directory
}

// A stamps file saved by a Windows editor (byte order mark, CRLF, tabs), and the stamps of
// a TUM-style list (seconds) named for what they are.
TEST(DatasetConfig, HeldOutStampsFromOtherEditors) {
  const fs::path stamps = temp_dir() / "held_out.txt";
  write_text(stamps,
             "\xEF\xBB\xBF"
             "1700000000100000000\r\n\t# the second\r\n1700000000200000000\t\r\n");
  EXPECT_EQ(load_held_out_stamps(stamps.string()),
            (std::vector<core::TimeNs>{1700000000100000000, 1700000000200000000}));
  write_text(stamps, "1305031102.175304\n");
  try {
    load_held_out_stamps(stamps.string());
    ADD_FAILURE() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 1: '1305031102.175304' is not an image stamp"));
    EXPECT_THAT(e.what(), HasSubstr("it looks like seconds"));
  }
}

}  // namespace
}  // namespace rmgs::bag
