#include "frontend/tracking_figures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace rmgs::frontend {
namespace {

constexpr core::TimeNs kMs = 1'000'000;

TEST(TrackingRecorder, NothingRecordedIsAllZero) {
  const TrackingFigures f = TrackingRecorder().figures();
  EXPECT_EQ(f.frames, 0u);
  EXPECT_EQ(f.p50_ms, 0.0);
  EXPECT_EQ(f.p99_ms, 0.0);
  EXPECT_EQ(f.max_ms, 0.0);
  EXPECT_EQ(f.late, 0u);
}

// 100 frames at 100.05 - k ms: nearest-rank percentiles within the 0.1 ms bins, never below
// the exact value; max, mean and last exact.
TEST(TrackingRecorder, PercentilesByNearestRankToTheBinResolution) {
  TrackingRecorder r;
  for (int k = 0; k < 100; ++k)  // descending: the order must not matter
    r.add_frame(k * 100 * kMs, 100.05 - k);
  const TrackingFigures f = r.figures();
  EXPECT_EQ(f.frames, 100u);
  EXPECT_GE(f.p50_ms, 50.05);
  EXPECT_LE(f.p50_ms, 50.05 + 0.1);
  EXPECT_GE(f.p90_ms, 90.05);
  EXPECT_LE(f.p90_ms, 90.05 + 0.1);
  EXPECT_GE(f.p99_ms, 99.05);
  EXPECT_LE(f.p99_ms, 99.05 + 0.1);
  EXPECT_DOUBLE_EQ(f.max_ms, 100.05);
  EXPECT_NEAR(f.mean_ms, 50.55, 1e-9);
  EXPECT_DOUBLE_EQ(f.last_ms, 100.05 - 99);
}

TEST(TrackingRecorder, CoarseBinsAboveAHundredMillisecondsAndAnOverflowBin) {
  TrackingRecorder r;
  r.add_frame(0, 250.5);  // 1 ms bins: reported as 251
  EXPECT_DOUBLE_EQ(r.figures().p50_ms, 250.5) << "never above the exact max";
  r.add_frame(100 * kMs, 5000.0);  // 10 ms bins
  r.add_frame(200 * kMs, 4e6);     // beyond 100 s: the overflow bin, max exact
  const TrackingFigures f = r.figures();
  EXPECT_DOUBLE_EQ(f.p50_ms, 5010.0);
  EXPECT_DOUBLE_EQ(f.max_ms, 4e6);
  EXPECT_DOUBLE_EQ(f.p99_ms, 1e5);
  TrackingRecorder one;
  one.add_frame(0, 250.5);
  one.add_frame(1, 250.2);
  EXPECT_DOUBLE_EQ(one.figures().p50_ms, 250.5) << "the bin's upper edge 251 is capped by max";
}

// A pose is late when its latency exceeds its own frame's period (the stamp gap); the
// first frame has none.
TEST(TrackingRecorder, LateAgainstEachFramesPeriod) {
  TrackingRecorder r;
  r.add_frame(0, 500);            // first: no period, not late
  r.add_frame(100 * kMs, 99.9);   // period 100 ms: in time
  r.add_frame(200 * kMs, 100.1);  // late
  r.add_frame(250 * kMs, 60);     // period 50 ms: late
  r.add_frame(450 * kMs, 150);    // period 200 ms: in time
  r.add_frame(450 * kMs, 150);    // same stamp: no period, not late
  EXPECT_EQ(r.figures().late, 2u);
}

TEST(TrackingRecorder, BadLatenciesCountAsZeroCountsAreCopiedWaitsSummed) {
  TrackingRecorder r;
  r.add_frame(0, -3);
  r.add_frame(100 * kMs, std::numeric_limits<double>::quiet_NaN());
  r.add_wait(0.2);  // a push that did not wait
  r.add_wait(30);
  r.add_wait(12.5);
  r.set_counts(4, 1);
  r.set_counts(5, 2);  // the latest wins
  const TrackingFigures f = r.figures();
  EXPECT_EQ(f.frames, 2u);
  EXPECT_EQ(f.max_ms, 0.0);
  EXPECT_EQ(f.dropped, 5u);
  EXPECT_EQ(f.resets, 2u);
  EXPECT_EQ(f.waits, 2u);
  EXPECT_DOUBLE_EQ(f.waited_ms, 42.5);
}

}  // namespace
}  // namespace rmgs::frontend
