// Tile versioning (viewer/tiled_map) and the publisher's ticks: insertion, optimization,
// pruning and loop correction move exactly the versions of the tiles they touch.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "fake_catalog.hpp"
#include "storage/tile_codec.hpp"
#include "viewer/frames.hpp"
#include "viewer/publisher.hpp"
#include "viewer/tiled_map.hpp"

namespace {

using namespace rmgs_viewer_test;
using rmgs::storage::TileKey;

std::uint32_t version(const TiledMap& m, TileKey k) {
  const auto it = m.tiles().find(k);
  return it == m.tiles().end() ? 0 : it->second.version;
}

TEST(TiledMap, VersionsMoveOnlyWhereTheContentChanged) {
  TiledMap m(8.0, true);
  Gaussians g = gaussians_in_tiles(2, 10, 8.0f);
  const auto t0 = Clock::now();
  TileUpdateStats s = m.update(g, t0);
  EXPECT_EQ(s.changed, 2u);
  EXPECT_EQ(version(m, {0, 0, 0}), 1u);
  EXPECT_EQ(version(m, {1, 0, 0}), 1u);
  EXPECT_EQ(m.live_tiles(), 2u);

  // The same map again: nothing moves.
  s = m.update(g, t0);
  EXPECT_EQ(s.changed, 0u);
  EXPECT_EQ(s.unchanged, 2u);

  // Insertion into a new tile: only that tile is new.
  Gaussians insert_only = gaussians_in_tiles(2, 10, 8.0f);
  insert_only.push_back({20.0f, 1.0f, 1.0f}, {-3, -3, -3}, {1, 0, 0, 0}, 0.0f,
                        std::vector<float>(12, 0.2f));
  s = m.update(insert_only, t0);
  EXPECT_EQ(s.changed, 1u);
  EXPECT_EQ(version(m, {2, 0, 0}), 1u);
  EXPECT_EQ(version(m, {0, 0, 0}), 1u);

  // Optimization moves a Gaussian of tile 0 by 1 mm: tile 0 only.
  Gaussians optimized = insert_only;
  optimized.means[3].x() += 1e-3f;
  s = m.update(optimized, t0);
  EXPECT_EQ(s.changed, 1u);
  EXPECT_EQ(version(m, {0, 0, 0}), 2u);
  EXPECT_EQ(version(m, {1, 0, 0}), 1u);
  EXPECT_EQ(version(m, {2, 0, 0}), 1u);

  // A colour change (SH 1 too) is a change; one below the wire's resolution is not.
  optimized.sh_of(12)[5] += 0.05f;
  s = m.update(optimized, t0);
  EXPECT_EQ(version(m, {1, 0, 0}), 2u);
  optimized.means[12].y() += 1e-6f;  // far below 0.12 mm
  s = m.update(optimized, t0);
  EXPECT_EQ(s.changed, 0u);

  // Loop correction moves a Gaussian from tile 0 into tile 1: both change.
  optimized.means[0].x() = 12.0f;
  s = m.update(optimized, t0);
  EXPECT_EQ(s.changed, 2u);
  EXPECT_EQ(version(m, {0, 0, 0}), 3u);
  EXPECT_EQ(version(m, {1, 0, 0}), 3u);

  // Pruning the only Gaussian of tile 2: a tombstone (count 0) with a new version.
  std::vector<std::uint8_t> keep(optimized.size(), 1);
  keep.back() = 0;
  optimized.keep_if(keep);
  const auto t1 = t0 + std::chrono::seconds(1);
  s = m.update(optimized, t1);
  EXPECT_EQ(s.removed, 1u);
  EXPECT_EQ(s.changed, 0u);
  const TileEntry& gone = m.tiles().at({2, 0, 0});
  EXPECT_EQ(gone.version, 2u);
  EXPECT_EQ(gone.count, 0u);
  EXPECT_EQ(gone.changed_at, t1);
  const auto d = rmgs::storage::decode_tile(gone.frame->data(), gone.frame->size());
  EXPECT_EQ(d.header.count, 0u);
  EXPECT_EQ(d.header.version, 2u);
  EXPECT_EQ(m.live_tiles(), 2u);
  EXPECT_EQ(version(m, {0, 0, 0}), 3u);  // untouched tiles keep theirs

  // It comes back: the version goes on from the tombstone's.
  optimized.push_back({20.0f, 2.0f, 2.0f}, {-3, -3, -3}, {1, 0, 0, 0}, 0.0f,
                      std::vector<float>(12, 0.2f));
  s = m.update(optimized, t1);
  EXPECT_EQ(version(m, {2, 0, 0}), 3u);
  EXPECT_EQ(m.tiles().at({2, 0, 0}).count, 1u);
}

TEST(TiledMap, EveryFrameDecodesToItsTileAndVersion) {
  TiledMap m(8.0, true);
  const Gaussians g = gaussians_in_tiles(4, 25, 8.0f);
  m.update(g, Clock::now());
  std::size_t total = 0;
  for (const auto& [key, e] : m.tiles()) {
    const auto d = rmgs::storage::decode_tile(e.frame->data(), e.frame->size());
    EXPECT_EQ(d.header.key, key);
    EXPECT_EQ(d.header.version, e.version);
    EXPECT_TRUE(d.header.has_sh1);
    total += d.header.count;
  }
  EXPECT_EQ(total, g.size());
  TiledMap plain(8.0, false);
  plain.update(g, Clock::now());
  EXPECT_EQ((*plain.tiles().begin()->second.frame)[1], 0);  // SH 1 off by config
}

TEST(TiledMap, BadGaussiansAreSkippedAndCounted) {
  TiledMap m(8.0, false);
  Gaussians g = gaussians_in_tiles(1, 5, 8.0f);
  g.means[1].x() = NAN;
  g.rotations[2] = Eigen::Vector4f::Zero();
  g.opacity_logits[3] = INFINITY;
  const TileUpdateStats s = m.update(g, Clock::now());
  EXPECT_EQ(s.skipped, 3u);
  EXPECT_EQ(m.tiles().at({0, 0, 0}).count, 2u);
  EXPECT_THROW(TiledMap(0.0, false), std::invalid_argument);
  EXPECT_THROW(TiledMap(8.0, false, 1000), std::invalid_argument);
}

TEST(Publisher, TicksPublishTilesTrajectoryAndStatus) {
  FakeCatalog catalog;
  auto feed = std::make_shared<FakeFeed>(true);
  catalog.session_feeds["ses-1"] = feed;
  feed->set_map(gaussians_in_tiles(3, 10, 8.0f));
  const rmgs::core::SE3 kf(rmgs::core::SO3(), rmgs::core::Vec3(1, 2, 3));
  feed->set_poses({kf, kf}, kf);
  ViewerConfig cfg;
  Publisher pub(catalog, cfg);
  EXPECT_THROW(pub.subscribe({Target::Kind::kSession, "nope"}), UnknownTarget);
  auto topic = pub.subscribe({Target::Kind::kSession, "ses-1"});
  EXPECT_EQ(pub.subscribe({Target::Kind::kSession, "ses-1"}), topic);  // shared
  EXPECT_EQ(topic->latest(), nullptr);

  EXPECT_EQ(pub.tick(true), 1u);
  auto s1 = topic->latest();
  ASSERT_NE(s1, nullptr);
  EXPECT_EQ(s1->tick, 1u);
  EXPECT_EQ(s1->live_tiles, 3u);
  EXPECT_TRUE(s1->live);
  EXPECT_TRUE(s1->sh1);
  EXPECT_EQ(s1->status["tiles"], 3);
  EXPECT_EQ(s1->status["live"], true);
  ASSERT_TRUE(s1->focus);
  EXPECT_FLOAT_EQ(s1->focus->z(), 3.0f);
  const Trajectory t = decode_trajectory(s1->trajectory->data(), s1->trajectory->size());
  EXPECT_EQ(t.keyframe_poses.size(), 2u);
  ASSERT_TRUE(t.camera);
  EXPECT_EQ(t.camera->width, 640);

  // Same map pointer: tiles keep their versions; the trajectory keeps its generation; the
  // status (the fake's frame counter moves) gets a new one.
  pub.tick(true);
  auto s2 = topic->latest();
  EXPECT_EQ(s2->trajectory_generation, s1->trajectory_generation);
  EXPECT_GT(s2->status_generation, s1->status_generation);
  EXPECT_EQ(s2->tiles->at({0, 0, 0}).version, 1u);

  // A failing feed keeps the last state.
  feed->set_failing(true);
  pub.tick(true);
  EXPECT_EQ(topic->latest(), s2);

  // Without subscribers the topic is dropped: ticks stop.
  topic.reset();
  s1.reset();
  s2.reset();
  EXPECT_EQ(pub.tick(true), 0u);
}

TEST(Publisher, ThreadTicksAtThePeriodAndCallsBack) {
  FakeCatalog catalog;
  auto feed = std::make_shared<FakeFeed>(false);
  catalog.map_feeds["map-1"] = feed;
  feed->set_map(gaussians_in_tiles(1, 3, 8.0f));
  ViewerConfig cfg;
  cfg.publish_period_s = 0.05;
  Publisher pub(catalog, cfg);
  std::atomic<int> published{0};
  pub.set_on_publish([&] { ++published; });
  pub.start();
  auto topic = pub.subscribe({Target::Kind::kMap, "map-1"});
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  pub.stop();
  ASSERT_NE(topic->latest(), nullptr);
  EXPECT_FALSE(topic->latest()->live);
  // ~8 ticks in 0.4 s; generous bounds for a loaded machine.
  EXPECT_GE(published.load(), 3);
  EXPECT_LE(published.load(), 12);
}

}  // namespace
