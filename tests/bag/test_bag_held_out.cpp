// Held-out (evaluation) images: the bag reader marks the images the dataset config lists by
// stamp or selects by the every-N rule.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <variant>
#include <vector>

#include "../core/log_capture_test_util.hpp"
#include "bag/bag_reader.hpp"
#include "bag/bag_writer.hpp"
#include "bag/dataset_config.hpp"
#include "bag_test_util.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr core::TimeNs kT0 = 1700000000'000000000;
constexpr core::TimeNs kImagePeriod = 100'000'000;  // 10 Hz
constexpr int kImages = 10;

core::TimeNs image_stamp(int k) {
  return kT0 + k * kImagePeriod;
}

// IMU at 200 Hz and 10 images. Images 3 and 4 are recorded in swapped order (within the
// reorder window), so record order and stamp order differ.
fs::path write_bag(const DatasetConfig& d) {
  const fs::path path = test::temp_bag("held_out.bag");
  BagWriter w(path.string(), d);
  for (int k = 0; k < kImages; ++k) {
    for (int j = 0; j < 20; ++j) {
      sensors::ImuSample s;
      s.stamp = image_stamp(k) + j * 5'000'000;
      s.accel = {0, 0, 1};
      s.unit = sensors::AccelUnit::kG;
      w.write(s);
    }
    const int which = k == 3 ? 4 : k == 4 ? 3 : k;
    sensors::CameraImage img;
    img.stamp = image_stamp(which);
    img.encoding = sensors::ImageEncoding::kJpeg;
    img.width = 64;
    img.height = 48;
    img.data = test::fake_jpeg(64, 48, std::uint8_t(which));
    w.write(img, image_stamp(k) + 1'000'000);
  }
  w.close();
  return path;
}

DatasetConfig camera_and_imu() {
  DatasetConfig d = test::livo2_dataset();
  d.lidar_topic.clear();
  return d;
}

struct ReadBack {
  std::vector<core::TimeNs> images;  // stamps, in yield order
  std::set<core::TimeNs> held_out;   // stamps of images marked held out
  std::size_t reader_count = 0;      // BagReader::held_out_images()
};

ReadBack read_back(const fs::path& bag, const DatasetConfig& d) {
  ReadBack r;
  BagReader reader(bag.string(), d);
  while (auto p = reader.next()) {
    if (const auto* img = std::get_if<sensors::CameraImage>(&*p)) {
      r.images.push_back(img->stamp);
      if (img->held_out) r.held_out.insert(img->stamp);
    }
  }
  r.reader_count = reader.held_out_images();
  return r;
}

using rmgs::test::LogCapture;

TEST(BagHeldOut, NothingIsHeldOutByDefault) {
  const DatasetConfig d = camera_and_imu();
  const ReadBack r = read_back(write_bag(d), d);
  ASSERT_EQ(r.images.size(), std::size_t(kImages));
  EXPECT_TRUE(r.held_out.empty());
  EXPECT_EQ(r.reader_count, 0u);
}

TEST(BagHeldOut, MarksExactlyTheListedStamps) {
  DatasetConfig d = camera_and_imu();
  const fs::path bag = write_bag(d);
  // 2, 3 (recorded after 4) and 7; a stamp 1 ns off image 5 and one past the end match nothing.
  // (Given unsorted, with a duplicate: the reader sorts its copy.)
  d.held_out_stamps = {image_stamp(7), image_stamp(3),  image_stamp(5) + 1,
                       image_stamp(2), image_stamp(20), image_stamp(3)};
  const ReadBack r = read_back(bag, d);
  ASSERT_EQ(r.images.size(), std::size_t(kImages));
  EXPECT_EQ(r.held_out, (std::set<core::TimeNs>{image_stamp(2), image_stamp(3), image_stamp(7)}));
  EXPECT_EQ(r.reader_count, 3u);
}

TEST(BagHeldOut, EveryNCountsTheImagesInYieldOrder) {
  DatasetConfig d = camera_and_imu();
  const fs::path bag = write_bag(d);
  d.held_out_every = 4;  // images 3 and 7 of the stamp-ordered stream, IMU not counted
  ReadBack r = read_back(bag, d);
  ASSERT_EQ(r.images.size(), std::size_t(kImages));
  for (int k = 0; k < kImages; ++k)
    ASSERT_EQ(r.images[k], image_stamp(k)) << "not in stamp order";
  EXPECT_EQ(r.held_out, (std::set<core::TimeNs>{image_stamp(3), image_stamp(7)}));
  EXPECT_EQ(r.reader_count, 2u);
  // The union with listed stamps (one of them also selected by the rule).
  d.held_out_stamps = {image_stamp(0), image_stamp(7)};
  r = read_back(bag, d);
  EXPECT_EQ(r.held_out, (std::set<core::TimeNs>{image_stamp(0), image_stamp(3), image_stamp(7)}));
  EXPECT_EQ(r.reader_count, 3u);
  d.held_out_stamps.clear();
  d.held_out_every = 1;  // every image
  EXPECT_EQ(read_back(bag, d).reader_count, std::size_t(kImages));
}

TEST(BagHeldOut, FromADatasetYamlBesideTheBag) {
  const DatasetConfig plain = camera_and_imu();
  const fs::path bag = write_bag(plain);
  const fs::path dir = bag.string() + ".d";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "held_out.txt") << "# evaluation views\n"
                                      << image_stamp(1) << "\n"
                                      << image_stamp(8) << "\n";
  DatasetConfig with_eval = plain;
  with_eval.held_out_stamps_path = "held_out.txt";
  std::ofstream(dir / "dataset.yaml") << dataset_config_to_yaml(with_eval);
  const DatasetConfig d = load_dataset_config((dir / "dataset.yaml").string());
  const ReadBack r = read_back(bag, d);
  EXPECT_EQ(r.held_out, (std::set<core::TimeNs>{image_stamp(1), image_stamp(8)}));
  EXPECT_EQ(r.reader_count, 2u);
}

TEST(BagHeldOut, StampsThatMatchNoImageAreAWarningNotAnError) {
  DatasetConfig d = camera_and_imu();
  const fs::path bag = write_bag(d);
  d.held_out_stamps_path = "/data/eval/held_out.txt";
  d.held_out_stamps = {image_stamp(2) + 500, image_stamp(40)};
  std::string log;
  {
    LogCapture capture;
    const ReadBack r = read_back(bag, d);
    EXPECT_EQ(r.images.size(), std::size_t(kImages));
    EXPECT_TRUE(r.held_out.empty());
    log = capture.text();
  }
  EXPECT_THAT(log, HasSubstr("warn"));
  EXPECT_THAT(log, HasSubstr("/data/eval/held_out.txt"));
  // Matching stamps: no warning.
  d.held_out_stamps = {image_stamp(2)};
  {
    LogCapture capture;
    EXPECT_EQ(read_back(bag, d).reader_count, 1u);
    log = capture.text();
  }
  EXPECT_THAT(log, ::testing::Not(HasSubstr("held-out")));
}

}  // namespace
}  // namespace rmgs::bag
