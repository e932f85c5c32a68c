// The per-client scheduler (viewer/client_schedule): order status → trajectory → nearest
// tile; a slow client sees the latest version of each tile and never more pending entries
// than tiles; acks give the latency.
#include <gtest/gtest.h>

#include <map>

#include "fake_catalog.hpp"
#include "storage/tile_codec.hpp"
#include "viewer/client_schedule.hpp"
#include "viewer/frames.hpp"

namespace {

using namespace rmgs_viewer_test;
using rmgs::storage::TileKey;
using Kind = PickedFrame::Kind;

// A state as the publisher makes it, from a TiledMap.
std::shared_ptr<PublishedState> state_of(const TiledMap& m, std::uint64_t generation,
                                         std::optional<Eigen::Vector3f> focus = std::nullopt) {
  auto s = std::make_shared<PublishedState>();
  s->tick = generation;
  s->tiles = std::make_shared<const TileTable>(m.tiles());
  s->live_tiles = m.live_tiles();
  s->status = {{"state", "tracking"}, {"tick", generation}};
  s->status_generation = generation;
  s->trajectory = std::make_shared<const std::vector<std::uint8_t>>(encode_trajectory({}));
  s->trajectory_generation = generation;
  s->focus = focus;
  return s;
}

TEST(ClientSchedule, StatusThenTrajectoryThenNearestTiles) {
  TiledMap m(8.0, false);
  m.update(gaussians_in_tiles(5, 4, 8.0f), Clock::now());
  // Focus in tile 3: tiles come 3, then 2 or 4, ...
  const auto s = state_of(m, 1, Eigen::Vector3f(3.5f * 8, 4, 4));
  ClientSchedule c;
  EXPECT_EQ(c.pending_tiles(*s), 5u);
  auto f = c.pick(*s, Clock::now());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->kind, Kind::kStatus);
  EXPECT_EQ(decode_status(f->frame->data(), f->frame->size())["tick"], 1);
  f = c.pick(*s, Clock::now());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->kind, Kind::kTrajectory);
  std::vector<int> order;
  while ((f = c.pick(*s, Clock::now()))) {
    ASSERT_EQ(f->kind, Kind::kTile);
    order.push_back(f->key.x);
  }
  ASSERT_EQ(order.size(), 5u);
  EXPECT_EQ(order[0], 3);
  EXPECT_EQ(std::abs(order[1] - 3), 1);
  EXPECT_EQ(std::abs(order[2] - 3), 1);
  EXPECT_EQ(c.pending_tiles(*s), 0u);
  EXPECT_FALSE(c.pick(*s, Clock::now()));  // nothing twice

  c.reset();  // a new subscription: everything again
  EXPECT_EQ(c.pending_tiles(*s), 5u);
}

TEST(ClientSchedule, ASlowClientGetsTheLatestVersionsAndNoBacklog) {
  const int tiles = 20;
  TiledMap m(8.0, true);
  Gaussians g = gaussians_in_tiles(tiles, 30, 8.0f);
  ClientSchedule slow;
  std::map<TileKey, std::uint32_t> received;
  std::map<TileKey, int> times;
  std::uint64_t generation = 0;
  std::size_t max_pending = 0, tile_frames = 0;
  for (int round = 0; round < 60; ++round) {
    // The map changes everywhere five times between two frames the client manages to take.
    for (int k = 0; k < 5; ++k) {
      for (auto& mean : g.means)
        mean.z() = std::fmod(mean.z() + 0.01f, 8.0f);
      m.update(g, Clock::now());
      ++generation;
    }
    const auto s = state_of(m, generation);
    max_pending = std::max(max_pending, slow.pending_tiles(*s));
    // It manages three frames per round: the status and trajectory (new every round) go
    // first, then one tile.
    std::optional<PickedFrame> f;
    for (int k = 0; k < 3; ++k)
      f = slow.pick(*s, Clock::now());
    ASSERT_TRUE(f);
    ASSERT_EQ(f->kind, Kind::kTile);
    ++tile_frames;
    // What is sent is the newest version, and the frame says so.
    EXPECT_EQ(f->version, s->tiles->at(f->key).version);
    const auto d = rmgs::storage::decode_tile(f->frame->data(), f->frame->size());
    EXPECT_EQ(d.header.version, f->version);
    EXPECT_EQ(d.header.key, f->key);
    EXPECT_GT(f->version, received[f->key]);  // never an older one after a newer
    received[f->key] = f->version;
    ++times[f->key];
  }
  EXPECT_LE(max_pending, std::size_t(tiles));  // one entry per tile at most, ever
  EXPECT_EQ(max_pending, std::size_t(tiles));  // (and the map did outrun the client)
  EXPECT_EQ(tile_frames, 60u);
  // 300 versions were published per tile; the client took each tile about 3 times, and
  // each time the newest (checked above), skipping the rest.
  EXPECT_EQ(received.size(), std::size_t(tiles));
  EXPECT_EQ(m.tiles().begin()->second.version, 300u);
  for (const auto& [key, v] : received)
    EXPECT_GE(v, 5u);
  // In sweeps: the near tile 0, changing all the time, did not starve the far ones.
  for (const auto& [key, n] : times)
    EXPECT_EQ(n, 3) << "tile " << key.x;
}

TEST(ClientSchedule, TombstonesOnlyForTilesTheClientHolds) {
  TiledMap m(8.0, false);
  Gaussians g = gaussians_in_tiles(2, 3, 8.0f);
  m.update(g, Clock::now());
  ClientSchedule holder;
  auto s = state_of(m, 1);
  while (holder.pick(*s, Clock::now())) {
  }
  // Tile 1 pruned away.
  std::vector<std::uint8_t> keep(g.size(), 1);
  for (int i = 3; i < 6; ++i)
    keep[i] = 0;
  g.keep_if(keep);
  m.update(g, Clock::now());
  s = state_of(m, 2);
  ClientSchedule newcomer;
  EXPECT_EQ(holder.pending_tiles(*s), 1u);    // the removal
  EXPECT_EQ(newcomer.pending_tiles(*s), 1u);  // tile 0 only, no removal of what it never had
  holder.pick(*s, Clock::now());              // status
  holder.pick(*s, Clock::now());              // trajectory
  const auto f = holder.pick(*s, Clock::now());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->key, (TileKey{1, 0, 0}));
  EXPECT_EQ(rmgs::storage::decode_tile(f->frame->data(), f->frame->size()).header.count, 0u);
}

TEST(ClientSchedule, AcksGiveTheLatencyFromTheChange) {
  TiledMap m(8.0, false);
  const auto changed = Clock::now();
  m.update(gaussians_in_tiles(2, 3, 8.0f), changed);
  ClientSchedule c;
  const auto s = state_of(m, 1);
  std::optional<PickedFrame> f;
  while ((f = c.pick(*s, changed)) && f->kind != Kind::kTile) {
  }
  ASSERT_TRUE(f);
  c.ack(f->key, f->version + 1, changed + std::chrono::milliseconds(5));  // not sent: ignored
  c.ack({9, 9, 9}, 1, changed);                                           // unknown: ignored
  EXPECT_EQ(c.latency().count, 0u);
  c.ack(f->key, f->version, changed + std::chrono::milliseconds(40));
  c.ack(f->key, f->version, changed + std::chrono::milliseconds(90));  // twice: once
  const LatencyStats l = c.latency();
  EXPECT_EQ(l.count, 1u);
  EXPECT_NEAR(l.p50_ms, 40.0, 1e-6);
  EXPECT_NEAR(l.max_ms, 40.0, 1e-6);
  // The next status carries it.
  auto s2 = state_of(m, 2);
  const auto st = c.pick(*s2, Clock::now());
  ASSERT_TRUE(st);
  ASSERT_EQ(st->kind, Kind::kStatus);
  const auto j = decode_status(st->frame->data(), st->frame->size());
  EXPECT_EQ(j["tile_latency_ms"]["count"], 1);
  EXPECT_NEAR(j["tile_latency_ms"]["p95"].get<double>(), 40.0, 1e-6);
}

}  // namespace
