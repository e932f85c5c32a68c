#include <gtest/gtest.h>

#include "core/error.hpp"
#include "frontend/lidar_cut.hpp"

namespace rmgs::frontend {
namespace {

constexpr core::TimeNs kT0 = 1'700'000'000LL * core::kNsPerSecond;
constexpr core::TimeNs kMs = 1'000'000;

// Points every 1 ms over 100 ms, slightly out of order (as Livox lines interleave).
sensors::LidarScan make_scan(core::TimeNs stamp, int n = 100) {
  sensors::LidarScan s;
  s.stamp = stamp;
  s.frame_id = "livox";
  for (int i = 0; i < n; ++i) {
    sensors::LidarPoint p;
    const int k = (i % 2 == 0 && i + 1 < n) ? i + 1 : (i % 2 == 1 ? i - 1 : i);
    p.offset_ns = static_cast<std::uint32_t>(k * kMs);
    p.x = static_cast<float>(k);
    p.intensity = static_cast<float>(i);
    s.points.push_back(p);
  }
  return s;
}

TEST(LidarCut, SplitsByAbsoluteTime) {
  const sensors::LidarScan scan = make_scan(kT0);
  const ScanSplit s = split_scan_at(scan, kT0 + 40 * kMs);
  ASSERT_EQ(s.before.points.size(), 41u);  // offsets 0..40 ms, the cut included
  EXPECT_EQ(s.after.points.size(), 59u);
  for (const auto& p : s.before.points)
    EXPECT_LE(p.offset_ns, 40 * kMs);
  for (const auto& p : s.after.points)
    EXPECT_GT(p.offset_ns, 40 * kMs);
  EXPECT_EQ(s.before.stamp, kT0);
  EXPECT_EQ(s.after.stamp, kT0);
  EXPECT_EQ(s.after.frame_id, "livox");
  // Order within each part is the scan's order.
  for (std::size_t i = 1; i < s.before.points.size(); ++i)
    EXPECT_LT(s.before.points[i - 1].intensity, s.before.points[i].intensity);
}

TEST(LidarCut, SplitHonoursTheLidarTimeOffset) {
  const sensors::LidarScan scan = make_scan(kT0);
  // The LiDAR clock lags by 10 ms: an IMU-clock cut at +40 ms is +30 ms on the scan.
  const ScanSplit s = split_scan_at(scan, kT0 + 40 * kMs, 10 * kMs);
  EXPECT_EQ(s.before.points.size(), 31u);
  EXPECT_TRUE(split_scan_at(scan, kT0 - 1).before.points.empty());
  EXPECT_TRUE(split_scan_at(scan, kT0 + kMs * 1000).after.points.empty());
}

TEST(LidarCut, BufferCarriesTheRemainderToTheNextCut) {
  LidarCutBuffer buf(2 * kMs);  // the LiDAR clock lags the IMU clock by 2 ms
  buf.push(make_scan(kT0));
  EXPECT_EQ(buf.latest_time(), kT0 + 99 * kMs + 2 * kMs);
  const sensors::LidarScan a = buf.cut(kT0 + 32 * kMs);  // LiDAR times 0..30 ms
  EXPECT_EQ(a.points.size(), 31u);
  EXPECT_EQ(a.stamp, kT0);
  EXPECT_EQ(buf.size(), 69u);
  buf.push(make_scan(kT0 + 100 * kMs));
  const sensors::LidarScan b = buf.cut(kT0 + 152 * kMs);  // LiDAR times 31..150 ms
  EXPECT_EQ(b.points.size(), 120u);
  EXPECT_EQ(b.stamp, kT0 + 31 * kMs);
  EXPECT_EQ(b.frame_id, "livox");
  // Every point keeps its absolute time: the x of a point is its ms index in its scan.
  for (const auto& p : b.points) {
    const core::TimeNs t = b.stamp + p.offset_ns;
    const core::TimeNs own = (t - kT0) % (100 * kMs);
    EXPECT_EQ(own, static_cast<core::TimeNs>(p.x) * kMs);
    EXPECT_LE(t, kT0 + 150 * kMs);
  }
  EXPECT_EQ(buf.size(), 49u);
  // Nothing before the cut: an empty scan at the cut's LiDAR-clock time.
  const sensors::LidarScan none = buf.cut(kT0 + 100 * kMs);
  EXPECT_TRUE(none.points.empty());
  EXPECT_EQ(none.stamp, kT0 + 98 * kMs);
}

TEST(LidarCut, RejectsASpanThatOffsetsCannotHold) {
  LidarCutBuffer buf;
  buf.push(make_scan(kT0, 2));
  buf.push(make_scan(kT0 + 5 * core::kNsPerSecond, 2));
  EXPECT_THROW(buf.cut(kT0 + 6 * core::kNsPerSecond), core::InputError);
}

}  // namespace
}  // namespace rmgs::frontend
