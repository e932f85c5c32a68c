#include "service/mapping_shedding.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "core/config_node.hpp"
#include "core/error.hpp"
#include "service/tracking_monitor.hpp"

namespace rmgs::service {
namespace {

TrackingFirstConfig config() {
  TrackingFirstConfig c;
  c.shed_above_ms = 40;
  c.calm_below_ms = 20;
  c.calm_frames = 3;
  c.max_level = 2;
  return c;
}

std::vector<int> levels(MappingShedPolicy& p, const std::vector<double>& latencies) {
  std::vector<int> out;
  for (const double ms : latencies)
    out.push_back(p.observe(ms));
  return out;
}

TEST(MappingShedPolicy, EachSlowFrameRaisesTheLevelUpToItsMaximum) {
  MappingShedPolicy p(config());
  EXPECT_EQ(levels(p, {10, 41, 30, 45, 90, 200}), (std::vector<int>{0, 1, 1, 2, 2, 2}));
  EXPECT_EQ(p.figures().raises, 2u);
  EXPECT_EQ(p.figures().max_level_reached, 2);
  EXPECT_EQ(p.figures().frames_shedding, 5u);
  EXPECT_EQ(levels(p, {40}), (std::vector<int>{2})) << "exactly the threshold is not slow";
}

TEST(MappingShedPolicy, CalmFramesInARowLowerItOneLevelAtATime) {
  MappingShedPolicy p(config());
  levels(p, {50, 50});
  // Two calm frames, then one in between restarts the count; then 3 + 3 calm ones.
  EXPECT_EQ(levels(p, {10, 10, 30, 10, 10, 10, 10, 10, 10, 10}),
            (std::vector<int>{2, 2, 2, 2, 2, 1, 1, 1, 0, 0}));
  EXPECT_EQ(p.figures().level, 0);
  EXPECT_EQ(p.figures().max_level_reached, 2);
  // A slow frame restarts the calm count too.
  EXPECT_EQ(levels(p, {50, 10, 10, 50, 10, 10, 10}), (std::vector<int>{1, 1, 1, 2, 2, 2, 1}));
}

TEST(MappingShedPolicy, OffMeansLevelZeroWhateverTheLatency) {
  TrackingFirstConfig c = config();
  c.shed = false;
  MappingShedPolicy p(c);
  EXPECT_EQ(levels(p, {100, 500, 900}), (std::vector<int>{0, 0, 0}));
  EXPECT_EQ(p.figures().raises, 0u);
  EXPECT_EQ(p.figures().frames_shedding, 0u);
  c.shed = true;
  c.max_level = 0;
  MappingShedPolicy none(c);
  EXPECT_EQ(levels(none, {100, 500}), (std::vector<int>{0, 0}));
}

// A stream arriving faster than real time (a bag uploaded as fast as possible) waits in
// the queue by design: no shedding, and the level it had is given back at once.
TEST(MappingShedPolicy, AStreamThatIsNotLivePacedShedsNothing) {
  MappingShedPolicy p(config());
  EXPECT_EQ(p.observe(100), 1);
  EXPECT_EQ(p.observe(100), 2);
  EXPECT_EQ(p.observe(100, /*paced=*/false), 0);
  EXPECT_EQ(p.observe(500, false), 0);
  EXPECT_EQ(p.observe(10), 0);
  EXPECT_EQ(p.observe(100), 1) << "paced again: the rules apply again";
  EXPECT_EQ(p.figures().max_level_reached, 2);
  EXPECT_EQ(p.figures().raises, 3u);
}

// Live pacing from stream and wall time: 1× (and a little faster: bursts, clock skew) is
// live; an upload at 2× or as fast as possible is not, once past the first second.
TEST(MappingShedPolicy, LivePacedMeansStreamTimeNoFasterThanWallTime) {
  EXPECT_TRUE(live_paced(0.0, 0.0));
  EXPECT_TRUE(live_paced(60.0, 60.0));    // 1×
  EXPECT_TRUE(live_paced(60.0, 50.0));    // 1.2×: skew and bursts
  EXPECT_TRUE(live_paced(1.0, 0.0));      // the first second's burst
  EXPECT_FALSE(live_paced(120.0, 60.0));  // 2×
  EXPECT_FALSE(live_paced(30.0, 2.0));    // as fast as possible
  EXPECT_FALSE(live_paced(1.5, 0.0));
}

TEST(MappingShedPolicy, RejectsABadConfig) {
  TrackingFirstConfig c = config();
  c.calm_below_ms = 40;
  EXPECT_THROW(MappingShedPolicy{c}, std::invalid_argument);
  c = config();
  c.mapping_nice = 20;
  EXPECT_THROW(MappingShedPolicy{c}, std::invalid_argument);
  c = config();
  c.mapping_threads = -1;
  EXPECT_THROW(MappingShedPolicy{c}, std::invalid_argument);
  c = config();
  c.calm_frames = 0;
  EXPECT_THROW(MappingShedPolicy{c}, std::invalid_argument);
}

TEST(TrackingFirstConfig, ParsesAndNamesTheBadKey) {
  const auto parse = [](const std::string& yaml) {
    return parse_tracking_first_config(core::ConfigNode::from_string(yaml, "t.yaml"));
  };
  const TrackingFirstConfig c = parse(
      "mapping_nice: 4\nmapper_nice: 2\nmapping_threads: 0\nshed: false\nshed_above_ms: "
      "80\ncalm_below_ms: "
      "30\ncalm_frames: 9\n"
      "max_level: 5\n");
  EXPECT_EQ(c.mapping_nice, 4);
  EXPECT_EQ(c.mapper_nice, 2);
  EXPECT_EQ(c.mapping_threads, 0);
  EXPECT_FALSE(c.shed);
  EXPECT_DOUBLE_EQ(c.shed_above_ms, 80);
  EXPECT_DOUBLE_EQ(c.calm_below_ms, 30);
  EXPECT_EQ(c.calm_frames, 9);
  EXPECT_EQ(c.max_level, 5);
  const auto fails_naming = [&](const std::string& yaml, const std::string& key) {
    try {
      parse(yaml);
      ADD_FAILURE() << yaml << " was accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  fails_naming("mapping_nice: 20\n", "mapping_nice");
  fails_naming("mapping_nice: -1\n", "mapping_nice");
  fails_naming("mapper_nice: 20\n", "mapper_nice");
  fails_naming("mapping_threads: -1\n", "mapping_threads");
  fails_naming("mapping_threads: two\n", "mapping_threads");
  fails_naming("calm_below_ms: 50\n", "calm_below_ms");  // not below shed_above_ms (40)
  fails_naming("shed_above_ms: 0\n", "shed_above_ms");
  fails_naming("calm_frames: 0\n", "calm_frames");
  fails_naming("shed_latency_ms: 10\n", "shed_latency_ms");  // unknown
}

// The monitor joins the recorder and the policy as the pipeline's front-end thread uses them.
TEST(TrackingMonitor, RecordsEveryPoseAndTracksTheLevel) {
  TrackingMonitor m(config());
  EXPECT_EQ(m.frame_out(0, 10), 0);
  EXPECT_EQ(m.frame_out(100'000'000, 150), 1);  // late too: 150 ms over a 100 ms period
  EXPECT_EQ(m.level(), 1);
  m.set_counts(2, 1);
  const frontend::TrackingFigures t = m.tracking();
  EXPECT_EQ(t.frames, 2u);
  EXPECT_EQ(t.late, 1u);
  EXPECT_DOUBLE_EQ(t.max_ms, 150);
  EXPECT_EQ(t.dropped, 2u);
  EXPECT_EQ(t.resets, 1u);
  EXPECT_EQ(m.shedding().raises, 1u);
  EXPECT_EQ(m.frame_out(200'000'000, 150, /*paced=*/false), 0);
  EXPECT_EQ(m.level(), 0);
  EXPECT_EQ(m.tracking().frames, 3u) << "recorded whatever the pace";
}

}  // namespace
}  // namespace rmgs::service
