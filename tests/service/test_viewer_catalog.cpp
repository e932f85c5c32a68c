// service::ViewerCatalog over a real map store and session registry: PROTOCOL.md's Map
// and Session objects, the default target, feeds of stored maps and finished sessions,
// unknown ids. (A live session's feed is covered end to end by integration.viewer_live.)
#include <gtest/gtest.h>

#include "../storage/map_store_test_util.hpp"
#include "service/session_status_proto.hpp"
#include "service/viewer_catalog.hpp"

namespace {

using namespace rmgs_store_test;
using rmgs::service::SessionRegistry;
using rmgs::service::ViewerCatalog;
using rmgs::viewer::Target;

class ViewerCatalogTest : public TempDirTest {
 protected:
  // A map with one segment of 50 Gaussians and two keyframes (one held out).
  std::string stored_map(const std::string& name) {
    const std::string map = store_->create_map(name);
    const std::string ses = store_->create_session(map);
    storage::CheckpointData d;
    storage::SegmentRecord seg;
    seg.id = 0;
    seg.gaussians = random_gaussians(1, 50, 3);
    seg.intrinsics = storage::Pinhole{100, 101, 20, 15};
    d.segments.push_back(std::move(seg));
    d.keyframes.push_back(make_keyframe(0, 0));
    Keyframe held = make_keyframe(1, 0);
    held.held_out = true;
    d.keyframes.push_back(held);
    store_->checkpoint(ses, d);
    store_->finish_session(ses);
    return map;
  }
  void SetUp() override {
    TempDirTest::SetUp();
    store_ = std::make_unique<storage::MapStore>(db_path());
  }
  std::unique_ptr<storage::MapStore> store_;
  SessionRegistry sessions_{4};
};

TEST_F(ViewerCatalogTest, MapsNewestFirstWithTheProtocolFields) {
  ViewerCatalog c(sessions_, *store_);
  EXPECT_TRUE(c.maps().empty());
  EXPECT_FALSE(c.default_target());
  store_->create_map("empty");  // no Gaussians: never the default
  EXPECT_FALSE(c.default_target());
  const std::string a = stored_map("first");
  const std::string b = stored_map("second");
  const auto maps = c.maps();
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps[0]["id"], b);
  EXPECT_EQ(maps[1]["id"], a);
  for (const char* key :
       {"id", "name", "created_ns", "updated_ns", "segments", "keyframes", "gaussians", "bounds"})
    EXPECT_TRUE(maps[0].contains(key)) << key;
  EXPECT_EQ(maps[0]["gaussians"], 50);
  EXPECT_EQ(maps[0]["bounds"]["min"].size(), 3u);
  EXPECT_TRUE(maps[2]["bounds"].is_null());
  const auto t = c.default_target();
  ASSERT_TRUE(t);
  EXPECT_EQ(t->kind, Target::Kind::kMap);
  EXPECT_EQ(t->id, b);
}

TEST_F(ViewerCatalogTest, AStoredMapFeedLoadsOnceAndShowsItsKeyframes) {
  ViewerCatalog c(sessions_, *store_);
  const std::string m = stored_map("m");
  auto feed = c.open({Target::Kind::kMap, m});
  EXPECT_FALSE(feed->live());
  const auto s1 = feed->snapshot();
  ASSERT_TRUE(s1.gaussians);
  EXPECT_EQ(s1.gaussians->size(), 50u);
  EXPECT_EQ(s1.gaussians->sh_degree, 1);
  EXPECT_EQ(s1.keyframe_poses.size(), 1u);  // the held-out view is not on the trajectory
  ASSERT_TRUE(s1.camera);
  EXPECT_EQ(s1.camera->width, 40);
  EXPECT_EQ(s1.camera->fx, 100);
  EXPECT_EQ(s1.status["gaussians"], 50);
  EXPECT_FALSE(s1.live);
  EXPECT_EQ(feed->snapshot().gaussians, s1.gaussians);  // same pointer: not re-tiled
  EXPECT_THROW(c.open({Target::Kind::kMap, "map-404"}), rmgs::viewer::UnknownTarget);
  EXPECT_THROW(c.open({Target::Kind::kSession, "ses-404"}), rmgs::viewer::UnknownTarget);
}

TEST_F(ViewerCatalogTest, AFinishedSessionShowsItsStoredMap) {
  ViewerCatalog c(sessions_, *store_);
  const std::string m = stored_map("m");
  auto s = sessions_.create("walk", "ses-9", m);
  ASSERT_TRUE(s);
  s->final_status.frames = 77;
  s->final_status.state = rmgs::service::PipelineState::kFinished;
  sessions_.mark_finished(*s);
  const auto list = c.sessions();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["id"], "ses-9");
  EXPECT_EQ(list[0]["map_id"], m);
  EXPECT_EQ(list[0]["live"], false);
  EXPECT_EQ(list[0]["frames"], 77);
  EXPECT_EQ(list[0]["state"], "finished");
  EXPECT_EQ(*c.session("ses-9"), list[0]);
  EXPECT_FALSE(c.session("ses-1"));
  // Not live: the default is the stored map.
  EXPECT_EQ(c.default_target()->kind, Target::Kind::kMap);
  const auto snap = c.open({Target::Kind::kSession, "ses-9"})->snapshot();
  ASSERT_TRUE(snap.gaussians);
  EXPECT_EQ(snap.gaussians->size(), 50u);
  EXPECT_EQ(snap.status["frames"], 77);
  EXPECT_FALSE(snap.live);
}

// The status message tells the viewer how tracking kept up (issue 19), and the wire's
// SessionStatus carries the same figures.
TEST(ViewerStatus, CarriesTheTrackingFigures) {
  rmgs::service::PipelineStatus st;
  st.tracking.frames = 120;
  st.tracking.p50_ms = 12.5;
  st.tracking.p99_ms = 44.25;
  st.tracking.max_ms = 80;
  st.tracking.last_ms = 11;
  st.tracking.late = 3;
  st.tracking.dropped = 2;
  st.tracking.resets = 1;
  st.tracking.p90_ms = 30.5;
  st.shedding.level = 2;
  st.shedding.max_level_reached = 3;
  st.optimizer_iterations_shed = 40;
  st.keyframes_shed = 4;
  st.tracking.waited_ms = 75.5;
  st.tracking.waits = 6;
  const nlohmann::json t = rmgs::service::viewer_status_json(st)["tracking"];
  EXPECT_EQ(t["frames"], 120);
  EXPECT_DOUBLE_EQ(t["latency_p50_ms"].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(t["latency_p99_ms"].get<double>(), 44.25);
  EXPECT_DOUBLE_EQ(t["latency_max_ms"].get<double>(), 80);
  EXPECT_DOUBLE_EQ(t["latency_last_ms"].get<double>(), 11);
  EXPECT_EQ(t["late"], 3);
  EXPECT_EQ(t["dropped"], 2);
  EXPECT_EQ(t["resets"], 1);
  EXPECT_EQ(t["shed_level"], 2);
  EXPECT_EQ(t["optimizer_iterations_shed"], 40);
  EXPECT_EQ(t["keyframes_shed"], 4);

  rmgs::service::Session session;
  session.id = "ses-1";
  const rmgs::v1::TrackingStatus p = rmgs::service::session_status_to_proto(session, st).tracking();
  EXPECT_EQ(p.frames(), 120u);
  EXPECT_DOUBLE_EQ(p.latency_p50_ms(), 12.5);
  EXPECT_DOUBLE_EQ(p.latency_p90_ms(), 30.5);
  EXPECT_DOUBLE_EQ(p.latency_p99_ms(), 44.25);
  EXPECT_DOUBLE_EQ(p.latency_max_ms(), 80);
  EXPECT_DOUBLE_EQ(p.latency_last_ms(), 11);
  EXPECT_EQ(p.frames_late(), 3u);
  EXPECT_EQ(p.frames_dropped(), 2u);
  EXPECT_EQ(p.resets(), 1u);
  EXPECT_EQ(p.shed_level(), 2u);
  EXPECT_EQ(p.shed_max_level(), 3u);
  EXPECT_EQ(p.optimizer_iterations_shed(), 40u);
  EXPECT_EQ(p.keyframes_shed(), 4u);
  EXPECT_DOUBLE_EQ(p.waited_on_mapper_ms(), 75.5);
  EXPECT_EQ(p.waits_on_mapper(), 6u);
}

}  // namespace
