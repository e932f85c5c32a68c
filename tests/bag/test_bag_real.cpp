// The reader on a bag recorded by ROS itself: imu_tools' sample (bz2 chunks, real
// connection headers), sensor_msgs/Imu x2144 + MagneticField over 31 s.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "bag/bag_info.hpp"
#include "bag/bag_reader.hpp"

namespace rmgs::bag {
namespace {

namespace fs = std::filesystem;

const fs::path kBag = fs::path(RMGS_SHARED_DATA) / "real/imu_bag/sparkfun_razor.bag";

class RealImuBag : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kBag)) GTEST_SKIP() << "real test bag absent: " << kBag;
  }
};

TEST_F(RealImuBag, InfoListsBothTopics) {
  const BagInfo info = read_bag_info(kBag.string());
  EXPECT_EQ(info.version, 200u);
  EXPECT_EQ(info.messages, 4288u);
  ASSERT_EQ(info.topics.size(), 2u);
  EXPECT_EQ(info.topics[0].topic, "/imu/data_raw");
  EXPECT_EQ(info.topics[0].type, "sensor_msgs/Imu");
  EXPECT_EQ(info.topics[0].md5, "6a62c6daae103f4ff57a132d6f95cec2");
  EXPECT_EQ(info.topics[0].messages, 2144u);
  EXPECT_NEAR(info.topics[0].rate_hz, 69.0, 1.0);
  EXPECT_EQ(info.topics[1].topic, "/imu/mag");
  EXPECT_EQ(info.topics[1].type, "sensor_msgs/MagneticField");
  EXPECT_NEAR((info.end - info.start) * 1e-9, 31.0, 0.1);
}

TEST_F(RealImuBag, ImuSamplesAreMonotonicAndMeasureGravityAtRest) {
  // The dataset config as a user would write it, through the YAML loader.
  const fs::path yaml = fs::temp_directory_path() / "rmgs_test_bag_sparkfun.yaml";
  std::ofstream(yaml) << "name: sparkfun_razor\n"
                         "imu:\n"
                         "  topic: /imu/data_raw\n"
                         "  type: sensor_msgs/Imu\n"
                         "  accel_unit: mps2\n";
  const DatasetConfig d = load_dataset_config(yaml.string());
  BagReader r(kBag.string(), d);
  EXPECT_EQ(r.message_count(), 2144u);
  std::vector<sensors::ImuSample> imu;
  while (auto p = r.next()) {
    ASSERT_TRUE(std::holds_alternative<sensors::ImuSample>(*p));
    imu.push_back(std::get<sensors::ImuSample>(*p));
  }
  ASSERT_EQ(imu.size(), 2144u);
  for (std::size_t i = 1; i < imu.size(); ++i)
    ASSERT_GT(imu[i].stamp, imu[i - 1].stamp) << i;
  EXPECT_EQ(imu.front().unit, sensors::AccelUnit::kMetersPerSecond2);
  // The board is moved about during the first seconds (|a| 4..12 m/s² in the first one) and
  // lies still towards the end: take the stillest 1-s window; its median |a| is gravity.
  double best_spread = 1e9, best_median = 0;
  for (core::TimeNs w = imu.front().stamp; w < imu.back().stamp; w += 1'000'000'000) {
    std::vector<double> norms;
    for (const auto& s : imu)
      if (s.stamp >= w && s.stamp < w + 1'000'000'000) norms.push_back(s.accel.norm());
    if (norms.size() < 50) continue;
    const auto [lo, hi] = std::minmax_element(norms.begin(), norms.end());
    const double spread = *hi - *lo;
    std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
    if (spread < best_spread) {
      best_spread = spread;
      best_median = norms[norms.size() / 2];
    }
  }
  EXPECT_LT(best_spread, 0.5) << "no 1-s window at rest";
  EXPECT_NEAR(best_median, 9.8, 0.5);
}

}  // namespace
}  // namespace rmgs::bag
