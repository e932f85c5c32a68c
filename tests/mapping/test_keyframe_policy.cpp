#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/config_node.hpp"
#include "core/error.hpp"
#include "map/keyframe.hpp"
#include "map/segment.hpp"
#include "mapping/keyframe_policy.hpp"
#include "mapping/window_sampler.hpp"

using rmgs::core::SE3;
using rmgs::core::SO3;
using rmgs::core::Vec3;
using rmgs::map::Segment;
using rmgs::mapping::FrameSummary;
using rmgs::mapping::KeyframeDecision;
using rmgs::mapping::KeyframePolicy;
using rmgs::mapping::KeyframePolicyConfig;
using rmgs::mapping::ViewCandidate;
using rmgs::mapping::WindowSampler;
using rmgs::mapping::WindowSamplerConfig;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

FrameSummary frame(std::uint64_t id, const SE3& T = SE3(), bool held_out = false,
                   bool has_image = true) {
  FrameSummary f;
  f.frame_id = id;
  f.stamp = static_cast<std::int64_t>(id) * 100'000'000;  // 10 Hz
  f.T_world_imu = T;
  f.held_out = held_out;
  f.has_image = has_image;
  return f;
}

SE3 at_x(double x) {
  return SE3(SO3(), Vec3(x, 0, 0));
}
SE3 yawed(double deg) {
  return SE3(SO3::exp(Vec3(0, 0, deg * kDeg)), Vec3::Zero());
}

KeyframePolicyConfig config(int gap, double trans_m = 1000, double rot_deg = 180) {
  KeyframePolicyConfig c;
  c.keyframe_gap = gap;
  c.loopframe_translation_m = trans_m;
  c.loopframe_rotation_deg = rot_deg;
  return c;
}

// Frame ids of the frames for which `pick` holds.
template <class Pick>
std::vector<std::uint64_t> frames_where(const std::vector<KeyframeDecision>& ds,
                                        const std::vector<FrameSummary>& fs, Pick pick) {
  std::vector<std::uint64_t> out;
  for (std::size_t i = 0; i < ds.size(); ++i)
    if (pick(ds[i])) out.push_back(fs[i].frame_id);
  return out;
}

std::vector<KeyframeDecision> run(KeyframePolicy& p, const std::vector<FrameSummary>& fs) {
  std::vector<KeyframeDecision> ds;
  for (const auto& f : fs)
    ds.push_back(p.add(f));
  return ds;
}

using Ids = std::vector<std::uint64_t>;

}  // namespace

TEST(KeyframePolicy, KeyframeEveryGapFrames) {
  KeyframePolicy p(config(3));
  std::vector<FrameSummary> fs;
  for (std::uint64_t i = 0; i < 10; ++i)
    fs.push_back(frame(i));
  const auto ds = run(p, fs);
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.keyframe; }), (Ids{0, 3, 6, 9}));
  EXPECT_EQ(ds[3].keyframe_id, 1u);
  EXPECT_EQ(ds[9].keyframe_id, 3u);
  // No motion: only the first keyframe is a loopframe.
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.loopframe; }), (Ids{0}));
}

TEST(KeyframePolicy, GapIsMeasuredInFrameIdsAndSkipsFramesWithoutImage) {
  KeyframePolicy p(config(3));
  // Frame 3 has no image: the keyframe moves to 4, and the next is 3 ids after it (7);
  // ids jump from 7 to 12, which is past the gap at once.
  std::vector<FrameSummary> fs = {frame(0),  frame(1), frame(2), frame(3, SE3(), false, false),
                                  frame(4),  frame(5), frame(6), frame(7),
                                  frame(12), frame(13)};
  const auto ds = run(p, fs);
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.keyframe; }), (Ids{0, 4, 7, 12}));
}

TEST(KeyframePolicy, TranslationSinceLastLoopframeTriggers) {
  KeyframePolicy p(config(1, 1.0, 180));
  std::vector<FrameSummary> fs;
  for (std::uint64_t k = 0; k < 12; ++k)
    fs.push_back(frame(k, at_x(0.25 * k)));
  const auto ds = run(p, fs);
  // Exactly 1.0 m (k = 4, k = 9) does not exceed the threshold; 1.25 m does. The motion is
  // measured from the last loopframe, not from the last keyframe (0.25 m steps).
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.loopframe; }), (Ids{0, 5, 10}));
}

TEST(KeyframePolicy, RotationSinceLastLoopframeTriggers) {
  KeyframePolicy p(config(1, 1000, 10));
  std::vector<FrameSummary> fs;
  for (std::uint64_t k = 0; k < 8; ++k)
    fs.push_back(frame(k, yawed(4.0 * k)));
  const auto ds = run(p, fs);
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.loopframe; }), (Ids{0, 3, 6}));
}

TEST(KeyframePolicy, TranslationIsMeasuredInTheLoopframesFrame) {
  // Rotating in place with the body 2 m from the world origin moves nothing: a relative
  // motion test, not a world-position one.
  KeyframePolicy p(config(1, 0.5, 180));
  const Vec3 t(2, 0, 0);
  std::vector<FrameSummary> fs;
  for (std::uint64_t k = 0; k < 4; ++k)
    fs.push_back(frame(k, SE3(SO3::exp(Vec3(0, 0, 30.0 * k * kDeg)), t)));
  fs.push_back(frame(4, SE3(SO3(), Vec3(2, 0.6, 0))));
  const auto ds = run(p, fs);
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.loopframe; }), (Ids{0, 4}));
}

TEST(KeyframePolicy, LoopframeClosesTheSegmentAndOpensTheNext) {
  KeyframePolicy p(config(1, 1.0, 180));
  std::vector<FrameSummary> fs;
  for (std::uint64_t k = 0; k < 7; ++k)
    fs.push_back(frame(k, at_x(0.25 * k)));
  const auto ds = run(p, fs);
  // Loopframes at frames 0 and 5 (keyframe ids equal frame ids with gap 1).
  ASSERT_TRUE(ds[5].loopframe);
  ASSERT_TRUE(ds[5].closed.has_value());
  const Segment& s0 = *ds[5].closed;
  EXPECT_EQ(s0.id, 0u);
  EXPECT_EQ(s0.keyframe_ids, (Ids{0, 1, 2, 3, 4}));
  EXPECT_EQ(s0.opened_by, 0u);
  EXPECT_EQ(s0.closed_by, std::optional<std::uint64_t>(5));
  EXPECT_NO_THROW(s0.check_consistent());
  EXPECT_EQ(ds[5].segment_id, 1u) << "the closing loopframe belongs to the new segment";
  for (int k = 0; k < 5; ++k)
    EXPECT_FALSE(ds[k].closed.has_value());
  ASSERT_TRUE(p.open_segment().has_value());
  EXPECT_EQ(p.open_segment()->keyframe_ids, (Ids{5, 6}));
}

TEST(KeyframePolicy, SegmentsPartitionTheTrainingKeyframes) {
  KeyframePolicy p(config(2, 0.7, 20));
  std::vector<FrameSummary> fs;
  for (std::uint64_t k = 0; k < 200; ++k) {
    // A wavy path with yaw swings; every 7th frame held out, every 11th has no image.
    const SE3 T(SO3::exp(Vec3(0, 0, 0.4 * std::sin(0.13 * k))),
                Vec3(0.11 * k, std::sin(0.05 * k), 0));
    fs.push_back(frame(k, T, k % 7 == 6, k % 11 != 10));
  }
  std::vector<Segment> segments;
  std::map<std::uint64_t, KeyframeDecision> by_keyframe;
  for (const auto& f : fs) {
    KeyframeDecision d = p.add(f);
    if (d.closed) segments.push_back(*d.closed);
    if (d.keyframe) by_keyframe[d.keyframe_id] = d;
  }
  auto last = p.finish();
  ASSERT_TRUE(last.has_value());
  EXPECT_FALSE(last->closed_by.has_value());
  segments.push_back(*last);
  ASSERT_GE(segments.size(), 4u) << "the path should cross several loopframe thresholds";

  std::map<std::uint64_t, int> seen;  // training keyframe id -> segments it is in
  std::set<std::uint64_t> held_seen;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    EXPECT_NO_THROW(s.check_consistent());
    EXPECT_EQ(s.id, i);
    EXPECT_TRUE(by_keyframe.at(s.opened_by).loopframe);
    if (i + 1 < segments.size()) {
      EXPECT_EQ(s.closed_by, std::optional<std::uint64_t>(segments[i + 1].opened_by));
    }
    for (const auto id : s.keyframe_ids) {
      ++seen[id];
      const KeyframeDecision& d = by_keyframe.at(id);
      EXPECT_FALSE(d.held_out);
      EXPECT_EQ(d.segment_id, s.id);
      EXPECT_EQ(d.loopframe, id == s.opened_by);
    }
    for (const auto id : s.held_out_keyframe_ids) {
      EXPECT_TRUE(by_keyframe.at(id).held_out);
      EXPECT_EQ(by_keyframe.at(id).segment_id, s.id);
      held_seen.insert(id);
    }
  }
  for (const auto& [id, d] : by_keyframe) {
    if (d.held_out) {
      EXPECT_FALSE(d.loopframe);
      EXPECT_EQ(held_seen.count(id), 1u) << "evaluation keyframe " << id << " in no segment";
    } else {
      EXPECT_EQ(seen[id], 1) << "training keyframe " << id << " not in exactly one segment";
    }
  }
  EXPECT_EQ(seen.size() + held_seen.size(), by_keyframe.size());
}

TEST(KeyframePolicy, HeldOutFramesAreEvaluationKeyframesOnly) {
  KeyframePolicy p(config(4, 0.5, 180));
  // Frame 0 held out (before any segment), frame 4 held out where the gap would pick it and
  // far away (it would be a loopframe), frame 6 held out between keyframes.
  std::vector<FrameSummary> fs = {
      frame(0, SE3(), true), frame(1), frame(2), frame(3), frame(4, at_x(50), true), frame(5),
      frame(6, SE3(), true), frame(7), frame(8), frame(9)};
  const auto ds = run(p, fs);
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.keyframe && d.held_out; }), (Ids{0, 4, 6}))
      << "every held-out frame with an image is kept for evaluation";
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.keyframe && !d.held_out; }), (Ids{1, 5, 9}))
      << "held-out frames do not move the gap: after 1 comes the first eligible frame >= 5";
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.loopframe; }), (Ids{1}));
  ASSERT_TRUE(p.open_segment().has_value());
  EXPECT_EQ(p.open_segment()->id, 0u);
  EXPECT_EQ(ds[0].segment_id, 0u) << "held out before the first segment: joins segment 0";
  EXPECT_EQ(p.open_segment()->held_out_keyframe_ids,
            (Ids{ds[0].keyframe_id, ds[4].keyframe_id, ds[6].keyframe_id}));
  EXPECT_EQ(p.open_segment()->keyframe_ids,
            (Ids{ds[1].keyframe_id, ds[5].keyframe_id, ds[9].keyframe_id}));
  // A held-out frame without an image is nothing.
  EXPECT_FALSE(p.add(frame(10, SE3(), true, false)).keyframe);
}

TEST(KeyframePolicy, FinishClosesTheLastSegmentOnce) {
  KeyframePolicy p(config(1));
  EXPECT_FALSE(p.add(frame(0, SE3(), true)).loopframe);
  p.add(frame(1));
  p.add(frame(2));
  auto s = p.finish();
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->keyframe_ids, (Ids{1, 2}));
  EXPECT_EQ(s->held_out_keyframe_ids, (Ids{0}));
  EXPECT_FALSE(s->closed_by.has_value());
  EXPECT_FALSE(p.open_segment().has_value());
  EXPECT_FALSE(p.finish().has_value());
  EXPECT_THROW(p.add(frame(3)), std::logic_error);

  KeyframePolicy empty(config(1));
  empty.add(frame(0, SE3(), false, false));
  EXPECT_FALSE(empty.finish().has_value()) << "no training keyframe, no segment";
}

// Shedding under load (issue 19): a scaled gap makes fewer training keyframes, counts each
// one the configured gap would have made, never drops a held-out keyframe, and a moving
// frame still opens a segment at the next keyframe the scaled gap allows.
TEST(KeyframePolicy, ScaledGapShedsTrainingKeyframesAndCountsThem) {
  KeyframePolicy p(config(3, 1.0));
  EXPECT_THROW(p.set_gap_scale(0), std::invalid_argument);
  std::vector<FrameSummary> fs;
  std::vector<KeyframeDecision> ds;
  const auto add = [&](FrameSummary f) {
    fs.push_back(f);
    ds.push_back(p.add(f));
  };
  for (std::uint64_t i = 0; i <= 6; ++i)  // gap 3: keyframes 0, 3, 6
    add(frame(i));
  EXPECT_EQ(p.keyframes_shed(), 0u);
  p.set_gap_scale(3);  // gap 9: the next keyframe is 15; 9 and 12 are shed
  for (std::uint64_t i = 7; i <= 15; ++i)
    add(frame(i, SE3(), /*held_out=*/i == 10));
  EXPECT_EQ(p.keyframes_shed(), 2u);
  p.set_gap_scale(2);  // gap 6: 18 shed, 21 a keyframe, and a loopframe since it moved 2 m
  for (std::uint64_t i = 16; i <= 21; ++i)
    add(frame(i, at_x(i >= 19 ? 2.0 : 0.0)));
  EXPECT_EQ(p.keyframes_shed(), 3u);
  p.set_gap_scale(1);  // back to gap 3: 24
  for (std::uint64_t i = 22; i <= 24; ++i)
    add(frame(i, at_x(2.0)));
  EXPECT_EQ(p.keyframes_shed(), 3u);
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.keyframe && !d.held_out; }),
            (Ids{0, 3, 6, 15, 21, 24}));
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.held_out; }), (Ids{10}));
  EXPECT_EQ(frames_where(ds, fs, [](auto& d) { return d.loopframe; }), (Ids{0, 21}));
}

TEST(KeyframePolicy, RejectsOutOfOrderFrames) {
  KeyframePolicy p(config(1));
  p.add(frame(5));
  EXPECT_THROW(p.add(frame(5)), std::invalid_argument);
  EXPECT_THROW(p.add(frame(4)), std::invalid_argument);
  FrameSummary back = frame(6);
  back.stamp = 0;
  EXPECT_THROW(p.add(back), std::invalid_argument);
  EXPECT_NO_THROW(p.add(frame(6)));
}

TEST(KeyframePolicyConfig, ParsesAndValidates) {
  using rmgs::core::ConfigError;
  using rmgs::core::ConfigNode;
  using rmgs::mapping::parse_keyframe_policy_config;
  const auto parse = [](const std::string& yaml) {
    return parse_keyframe_policy_config(ConfigNode::from_string(yaml, "<test>"));
  };
  const KeyframePolicyConfig d = parse("{}");
  EXPECT_EQ(d.keyframe_gap, KeyframePolicyConfig{}.keyframe_gap);
  const KeyframePolicyConfig c =
      parse("keyframe_gap: 3\nloopframe_translation_m: 2.5\nloopframe_rotation_deg: 30\n");
  EXPECT_EQ(c.keyframe_gap, 3);
  EXPECT_DOUBLE_EQ(c.loopframe_translation_m, 2.5);
  EXPECT_DOUBLE_EQ(c.loopframe_rotation_deg, 30);

  const auto error_of = [&](const std::string& yaml) -> std::string {
    try {
      parse(yaml);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("keyframe_gap: 0\n").find("keyframe_gap"), std::string::npos);
  EXPECT_NE(error_of("loopframe_rotation_deg: 181\n").find("loopframe_rotation_deg"),
            std::string::npos);
  EXPECT_NE(error_of("loopframe_translation_m: -1\n").find("loopframe_translation_m"),
            std::string::npos);
  EXPECT_NE(error_of("keyframe_gaps: 2\n").find("keyframe_gaps"), std::string::npos);
  EXPECT_NE(error_of("keyframe_gap: two\n"), "");

  EXPECT_THROW(KeyframePolicy(config(0)), std::invalid_argument);
  EXPECT_THROW(KeyframePolicy(config(1, 0.0, 10)), std::invalid_argument);
  EXPECT_THROW(KeyframePolicy(config(1, 1.0, 200)), std::invalid_argument);
}

namespace {

// Segments 0..4 with 4 keyframes each (ids 4s .. 4s+3); keyframe 4s+1 is held out.
std::vector<ViewCandidate> five_segments() {
  std::vector<ViewCandidate> c;
  for (std::uint64_t s = 0; s < 5; ++s)
    for (std::uint64_t i = 0; i < 4; ++i)
      c.push_back({4 * s + i, s, i == 1});
  return c;
}

WindowSamplerConfig windows(int segments, int recent, int history) {
  WindowSamplerConfig c;
  c.recent_segments = segments;
  c.recent_views = recent;
  c.history_views = history;
  return c;
}

}  // namespace

TEST(WindowSampler, RespectsWindowsAndNeverReturnsHeldOut) {
  WindowSampler sampler(windows(2, 2, 3), 7);
  const auto cands = five_segments();
  std::set<std::uint64_t> drawn;
  for (int it = 0; it < 300; ++it) {
    const auto ids = sampler.sample(cands);
    ASSERT_EQ(ids.size(), 5u);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::uint64_t seg = ids[k] / 4;
      EXPECT_NE(ids[k] % 4, 1u) << "held-out keyframe " << ids[k] << " returned";
      if (k < 2)
        EXPECT_GE(seg, 3u) << "recent draw outside the 2 newest segments";
      else
        EXPECT_LT(seg, 3u) << "history draw inside the recent window";
      drawn.insert(ids[k]);
    }
    EXPECT_EQ(std::set<std::uint64_t>(ids.begin(), ids.end()).size(), ids.size());
  }
  EXPECT_EQ(drawn.size(), 15u) << "every trainable keyframe is eventually drawn";
}

TEST(WindowSampler, DeterministicPerSeedAndIndependentOfInputOrder) {
  auto cands = five_segments();
  auto reversed = cands;
  std::reverse(reversed.begin(), reversed.end());
  WindowSampler a(windows(2, 2, 2), 42), b(windows(2, 2, 2), 42), c(windows(2, 2, 2), 43);
  bool differs = false;
  for (int it = 0; it < 20; ++it) {
    const auto ia = a.sample(cands);
    EXPECT_EQ(ia, b.sample(reversed));
    differs = differs || ia != c.sample(cands);
  }
  EXPECT_TRUE(differs) << "another seed should give another sequence";
}

TEST(WindowSampler, ShortWindowsGiveWhatTheyHave) {
  WindowSampler sampler(windows(2, 4, 4), 1);
  // One segment only: everything is recent, 3 trainable views, no history.
  std::vector<ViewCandidate> one = {{0, 0, false}, {1, 0, true}, {2, 0, false}, {3, 0, false}};
  auto ids = sampler.sample(one);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (Ids{0, 2, 3}));
  EXPECT_TRUE(sampler.sample(std::vector<ViewCandidate>{{0, 0, true}}).empty());
  EXPECT_TRUE(sampler.sample(std::vector<ViewCandidate>{}).empty());
  // Segment ids need not be contiguous: the recent window is the 2 highest present.
  std::vector<ViewCandidate> gappy = {{0, 1, false}, {1, 5, false}, {2, 9, false}};
  ids = sampler.sample(gappy);
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_EQ(std::set<std::uint64_t>(ids.begin(), ids.begin() + 2), (std::set<std::uint64_t>{1, 2}));
  EXPECT_EQ(ids[2], 0u);
  EXPECT_THROW(sampler.sample(std::vector<ViewCandidate>{{3, 0, false}, {3, 1, false}}),
               std::invalid_argument);
}

TEST(WindowSampler, TakesKeyframes) {
  std::vector<rmgs::map::Keyframe> kfs(3);
  for (std::uint64_t i = 0; i < 3; ++i) {
    kfs[i].id = 10 + i;
    kfs[i].segment_id = i;
  }
  kfs[2].held_out = true;
  WindowSampler sampler(windows(1, 1, 1), 3);
  EXPECT_EQ(sampler.sample(kfs), (Ids{11, 10})) << "recent = segment 1, history = segment 0";
}

TEST(WindowSamplerConfig, ParsesAndValidates) {
  using rmgs::core::ConfigError;
  using rmgs::core::ConfigNode;
  using rmgs::mapping::parse_window_sampler_config;
  const auto parse = [](const std::string& yaml) {
    return parse_window_sampler_config(ConfigNode::from_string(yaml, "<test>"));
  };
  const auto c = parse("recent_segments: 3\nrecent_views: 4\nhistory_views: 0\n");
  EXPECT_EQ(c.recent_segments, 3);
  EXPECT_EQ(c.recent_views, 4);
  EXPECT_EQ(c.history_views, 0);
  EXPECT_THROW(parse("recent_segments: 0\n"), ConfigError);
  EXPECT_THROW(parse("recent_views: 65\n"), ConfigError);
  EXPECT_THROW(parse("recent_views: 0\nhistory_views: 0\n"), ConfigError);
  EXPECT_THROW(parse("history: 1\n"), ConfigError);
  EXPECT_THROW(WindowSampler(windows(0, 1, 1), 0), std::invalid_argument);
  EXPECT_THROW(WindowSampler(windows(1, 0, 0), 0), std::invalid_argument);
}

TEST(MapContainers, KeyframeAndSegmentInvariants) {
  rmgs::map::Keyframe k;
  k.width = 2;
  k.height = 1;
  k.rgb.assign(6, 0);
  EXPECT_NO_THROW(k.check_consistent());
  k.depth = {1.f, 0.f};
  EXPECT_NO_THROW(k.check_consistent());
  k.depth = {1.f};
  EXPECT_THROW(k.check_consistent(), std::invalid_argument);
  k.depth = {1.f, -2.f};
  EXPECT_THROW(k.check_consistent(), std::invalid_argument);
  k.depth.clear();
  k.held_out = k.is_loopframe = true;
  EXPECT_THROW(k.check_consistent(), std::invalid_argument);
  k.held_out = false;
  k.rgb.pop_back();
  EXPECT_THROW(k.check_consistent(), std::invalid_argument);

  Segment s;
  s.opened_by = 3;
  EXPECT_THROW(s.check_consistent(), std::invalid_argument) << "no keyframes";
  s.keyframe_ids = {3, 4, 6};
  s.held_out_keyframe_ids = {5};
  s.closed_by = 7;
  EXPECT_NO_THROW(s.check_consistent());
  s.closed_by = 6;
  EXPECT_THROW(s.check_consistent(), std::invalid_argument);
  s.closed_by.reset();
  s.held_out_keyframe_ids = {4};
  EXPECT_THROW(s.check_consistent(), std::invalid_argument);
  s.held_out_keyframe_ids.clear();
  s.keyframe_ids = {3, 6, 4};
  EXPECT_THROW(s.check_consistent(), std::invalid_argument);
  s.keyframe_ids = {2, 3};
  EXPECT_THROW(s.check_consistent(), std::invalid_argument);
}
