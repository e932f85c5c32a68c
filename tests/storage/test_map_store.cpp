// storage::MapStore: round trips (Gaussians exact at every SH degree, keyframe poses and
// depth exact, PNG images exact and JPEG close), checkpoints that accumulate and upsert, a
// failing checkpoint that leaves the store as it was, reopening, validation, damaged blobs,
// the PLY and TUM exports, multi-session maps and the checkpoint buffer.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <thread>

#include "core/error.hpp"
#include "map_store_test_util.hpp"
#include "storage/checkpoint_buffer.hpp"
#include "storage/gaussian_ply.hpp"
#include "storage/map_store_rows.hpp"
#include "storage/sqlite_handle.hpp"
#include "storage/tum_trajectory.hpp"

using namespace rmgs_store_test;
using rmgs::core::InputError;
using namespace rmgs::storage;

namespace {

using MapStoreTest = TempDirTest;
using Blob = std::vector<std::uint8_t>;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_same_keyframe(const Keyframe& a, const Keyframe& b, bool exact_image) {
  const std::string what = "keyframe " + std::to_string(a.id);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.frame_id, b.frame_id) << what;
  EXPECT_EQ(a.stamp, b.stamp) << what;
  EXPECT_EQ(a.segment_id, b.segment_id) << what;
  EXPECT_EQ(a.held_out, b.held_out) << what;
  EXPECT_EQ(a.is_loopframe, b.is_loopframe) << what;
  EXPECT_EQ(a.width, b.width) << what;
  EXPECT_EQ(a.height, b.height) << what;
  expect_same_pose(a.T_world_imu, b.T_world_imu, what + " T_world_imu");
  expect_same_pose(a.T_world_camera, b.T_world_camera, what + " T_world_camera");
  EXPECT_EQ(a.depth, b.depth) << what;
  ASSERT_EQ(a.rgb.size(), b.rgb.size()) << what;
  if (exact_image) {
    EXPECT_EQ(a.rgb, b.rgb) << what;
  } else {
    double sum = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i)
      sum += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
    EXPECT_LT(sum / static_cast<double>(a.rgb.size()), 3.0) << what;
  }
}

// Rotations read back bit-exactly although SO3 re-normalizes what it reads.
TEST(StoredRotation, ReadsBackBitExactly) {
  std::mt19937 rng(3);
  int exact = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const core::SO3 R = random_pose(rng).rotation() * random_pose(rng).rotation();
    exact += core::SO3::from_wxyz(rmgs::storage::detail::stored_wxyz(R)).wxyz() == R.wxyz();
  }
  // SO3's normalization cannot reproduce every unit quaternion: for a few in 100000 no
  // stored value within 2 ulps reads back identically (they then differ by 1 ulp).
  EXPECT_GE(exact, n - n / 10000) << exact << " of " << n;
  std::printf("[ rotation ] %d of %d rotations read back bit-exactly\n", exact, n);
}

TEST_F(MapStoreTest, GaussiansRoundTripExactlyAtEveryDegree) {
  MapStore s(db_path());
  for (int degree = 0; degree <= 3; ++degree) {
    const std::string map_id = s.create_map("degree " + std::to_string(degree));
    const std::string ses = s.create_session(map_id);
    CheckpointData d;
    d.segments.push_back(make_segment(0, degree, 300, 1u + degree));
    d.segments.push_back(make_segment(1, degree, 0, 2u));  // an empty segment is allowed
    d.segments.push_back(make_segment(2, degree, 77, 3u + degree));
    s.checkpoint(ses, d);
    const StoredMap m = s.load_map(map_id);
    EXPECT_EQ(m.info.sh_degree, degree);
    EXPECT_EQ(m.info.gaussians, 377u);
    Gaussians all(degree);
    for (const auto& r : d.segments)
      all.append(r.gaussians);
    EXPECT_TRUE(same_gaussians(all, m.gaussians)) << "degree " << degree;
    ASSERT_EQ(m.segments.size(), 3u);
    ASSERT_EQ(m.gaussian_segment.size(), 377u);
    EXPECT_EQ(m.gaussian_segment[0], 0u);
    EXPECT_EQ(m.gaussian_segment[300], 2u);
    EXPECT_EQ(m.segments[2].gaussian_offset, 300u);
    EXPECT_EQ(m.segments[2].gaussian_count, 77u);
    EXPECT_EQ(m.segments[0].opened_by, std::optional<std::uint64_t>(0));
    EXPECT_EQ(m.segments[0].closed_by, std::optional<std::uint64_t>(4));
    EXPECT_EQ(m.segments[1].closed_by, std::nullopt);
    ASSERT_TRUE(m.segments[1].intrinsics);
    EXPECT_EQ(m.segments[1].intrinsics->fy, 301.25);
    EXPECT_EQ(m.segments[0].session_id, ses);
    EXPECT_EQ(m.next_segment_id, 3u);
  }
}

TEST_F(MapStoreTest, KeyframesRoundTripWithPngExactly) {
  MapStoreOptions o;
  o.image_codec = ImageCodec::kPng;
  MapStore s(db_path(), o);
  const std::string map_id = s.create_map("kf");
  const std::string ses = s.create_session(map_id);
  CheckpointData d;
  for (std::uint64_t i = 0; i < 6; ++i)
    d.keyframes.push_back(make_keyframe(i, i / 3, 40, 30, i != 2));
  s.checkpoint(ses, d);
  const StoredMap m = s.load_map(map_id);
  ASSERT_EQ(m.keyframes.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i)
    expect_same_keyframe(d.keyframes[i], m.keyframes[i], true);
  EXPECT_FALSE(m.keyframes[2].has_depth());
  EXPECT_EQ(m.next_keyframe_id, 6u);
  // Without images and depth: the rest is the same.
  LoadOptions lo;
  lo.images = lo.depth = false;
  const StoredMap light = s.load_map(map_id, lo);
  ASSERT_EQ(light.keyframes.size(), 6u);
  EXPECT_TRUE(light.keyframes[1].rgb.empty());
  EXPECT_TRUE(light.keyframes[1].depth.empty());
  EXPECT_EQ(light.keyframes[1].width, 40);
  expect_same_pose(light.keyframes[1].T_world_camera, d.keyframes[1].T_world_camera, "light");
}

TEST_F(MapStoreTest, KeyframesRoundTripWithJpegClosely) {
  MapStore s(db_path());  // JPEG by default
  const std::string map_id = s.create_map("kf");
  const std::string ses = s.create_session(map_id);
  CheckpointData d;
  for (std::uint64_t i = 0; i < 4; ++i)
    d.keyframes.push_back(make_keyframe(i, 0, 64, 48));
  s.checkpoint(ses, d);
  const StoredMap m = s.load_map(map_id);
  ASSERT_EQ(m.keyframes.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    expect_same_keyframe(d.keyframes[i], m.keyframes[i], false);
}

TEST_F(MapStoreTest, CheckpointsAccumulateAndUpsert) {
  MapStore s(db_path());
  const std::string map_id = s.create_map("grow");
  const std::string ses = s.create_session(map_id, "camera: {fx: 300}\n");
  CheckpointData a;
  a.segments = {make_segment(0, 2, 100, 1), make_segment(1, 2, 50, 2)};
  a.keyframes = {make_keyframe(0, 0), make_keyframe(1, 0), make_keyframe(4, 1)};
  a.edges = {make_edge(0, 1, EdgeKind::kOdometry)};
  a.report_json = R"({"checkpoint": 1})";
  s.checkpoint(ses, a);
  EXPECT_EQ(s.map_info(map_id).gaussians, 150u);

  // Segment 1 re-optimized (fewer Gaussians), segment 2 new, keyframe 4 moved, a loop edge.
  CheckpointData b;
  b.segments = {make_segment(1, 2, 30, 9), make_segment(2, 2, 20, 3)};
  Keyframe moved = make_keyframe(4, 1);
  moved.T_world_imu = core::SE3(moved.T_world_imu.rotation(), core::Vec3(1, 2, 3));
  b.keyframes = {moved, make_keyframe(8, 2)};
  b.edges = {make_edge(0, 1, EdgeKind::kOdometry), make_edge(2, 0, EdgeKind::kLoop)};
  b.edges[0].information(0, 0) = 99;
  s.checkpoint(ses, b);

  const StoredMap m = s.load_map(map_id);
  EXPECT_EQ(m.info.gaussians, 150u);  // 100 + 30 + 20
  EXPECT_EQ(m.info.segments, 3u);
  EXPECT_EQ(m.info.keyframes, 4u);
  EXPECT_EQ(m.info.edges, 2u);
  ASSERT_EQ(m.segments.size(), 3u);
  EXPECT_EQ(m.segments[1].gaussian_count, 30u);
  Gaussians expect(2);
  expect.append(a.segments[0].gaussians);
  expect.append(b.segments[0].gaussians);
  expect.append(b.segments[1].gaussians);
  EXPECT_TRUE(same_gaussians(expect, m.gaussians));
  ASSERT_EQ(m.keyframes.size(), 4u);
  EXPECT_EQ(m.keyframes[2].id, 4u);
  EXPECT_EQ(m.keyframes[2].T_world_imu.translation(), core::Vec3(1, 2, 3));
  ASSERT_EQ(m.edges.size(), 2u);
  EXPECT_EQ(m.edges[0].from, 0u);
  EXPECT_EQ(m.edges[0].kind, EdgeKind::kOdometry);
  EXPECT_EQ(m.edges[0].information(0, 0), 99);
  EXPECT_EQ(m.edges[0].information(2, 5), 25.125);  // row-major order survives
  EXPECT_EQ(m.edges[1].kind, EdgeKind::kLoop);
  expect_same_pose(m.edges[1].T_from_to, b.edges[1].T_from_to, "loop edge");

  const std::vector<rmgs::map::Segment> structure = segment_structures(m);
  ASSERT_EQ(structure.size(), 3u);
  EXPECT_EQ(structure[0].keyframe_ids, (std::vector<std::uint64_t>{0, 1}));
  EXPECT_EQ(structure[0].opened_by, 0u);
  EXPECT_EQ(structure[0].closed_by, std::optional<std::uint64_t>(4));
  EXPECT_EQ(structure[1].keyframe_ids, (std::vector<std::uint64_t>{4}));
  EXPECT_EQ(structure[2].keyframe_ids, (std::vector<std::uint64_t>{8}));
  EXPECT_NO_THROW(structure[0].check_consistent());
  EXPECT_NO_THROW(structure[1].check_consistent());

  const SessionInfo si = s.session_info(ses);
  EXPECT_EQ(si.checkpoints, 2u);
  EXPECT_EQ(si.report_json, R"({"checkpoint": 1})");  // b had no report: kept
  EXPECT_EQ(si.sensor_config_yaml, "camera: {fx: 300}\n");
  EXPECT_FALSE(si.finished);
  EXPECT_GT(si.last_checkpoint_ns, 0);
}

// Row counts and the content of every table: equal snapshots mean nothing changed.
struct Snapshot {
  StoredMap map;
  SessionInfo session;
};
Snapshot snapshot(MapStore& s, const std::string& map_id, const std::string& ses) {
  return {s.load_map(map_id), s.session_info(ses)};
}
void expect_unchanged(const Snapshot& a, const Snapshot& b) {
  EXPECT_TRUE(same_gaussians(a.map.gaussians, b.map.gaussians));
  EXPECT_EQ(a.map.info.gaussians, b.map.info.gaussians);
  EXPECT_EQ(a.map.info.updated_ns, b.map.info.updated_ns);
  EXPECT_EQ(a.map.segments.size(), b.map.segments.size());
  EXPECT_EQ(a.map.keyframes.size(), b.map.keyframes.size());
  EXPECT_EQ(a.map.edges.size(), b.map.edges.size());
  EXPECT_EQ(a.session.checkpoints, b.session.checkpoints);
  EXPECT_EQ(a.session.report_json, b.session.report_json);
}

TEST_F(MapStoreTest, FailedCheckpointLeavesTheStoreAsBefore) {
  MapStoreOptions o;
  std::size_t throw_at = 0;
  o.on_checkpoint_row = [&](std::size_t rows) {
    if (rows == throw_at) throw std::runtime_error("disk on fire");
  };
  MapStore s(db_path(), o);
  const std::string map_id = s.create_map("atomic");
  const std::string ses = s.create_session(map_id);
  CheckpointData first;
  first.segments = {make_segment(0, 1, 40, 1)};
  first.keyframes = {make_keyframe(0, 0)};
  first.report_json = "{}";
  s.checkpoint(ses, first);
  const Snapshot before = snapshot(s, map_id, ses);

  // An invalid keyframe after valid segments: nothing of it is written.
  CheckpointData bad;
  bad.segments = {make_segment(0, 1, 10, 5), make_segment(1, 1, 20, 6)};
  bad.keyframes = {make_keyframe(1, 1), make_keyframe(2, 1)};
  bad.keyframes[1].rgb.pop_back();
  bad.report_json = R"({"bad": true})";
  const std::string err = error_of([&] { s.checkpoint(ses, bad); });
  EXPECT_NE(err.find("checkpoint of " + ses + ": Keyframe 2: rgb has"), std::string::npos) << err;
  expect_unchanged(before, snapshot(s, map_id, ses));

  // A failure after rows were written inside the transaction (two segments, one keyframe):
  // rolled back.
  bad.keyframes[1] = make_keyframe(2, 1);
  throw_at = 3;
  EXPECT_THROW(s.checkpoint(ses, bad), std::runtime_error);
  expect_unchanged(before, snapshot(s, map_id, ses));

  // The store still works afterwards.
  throw_at = 0;
  s.checkpoint(ses, bad);
  EXPECT_EQ(s.map_info(map_id).gaussians, 30u);
  EXPECT_EQ(s.session_info(ses).checkpoints, 2u);
}

TEST_F(MapStoreTest, ReopenAfterCloseSeesEverything) {
  std::string map_id, ses;
  CheckpointData d;
  d.segments = {make_segment(3, 3, 64, 4)};
  d.keyframes = {make_keyframe(12, 3), make_keyframe(13, 3)};
  {
    const auto s = MapStore::open_dir(path("data/dir"));
    EXPECT_EQ(s->path(), path("data/dir/rmgs.db"));
    map_id = s->create_map("persist");
    ses = s->create_session(map_id);
    s->checkpoint(ses, d);
    s->finish_session(ses, R"({"ate_m": 0.05})");
  }
  EXPECT_FALSE(fs::exists(path("data/dir/rmgs.db-wal")) &&
               fs::file_size(path("data/dir/rmgs.db-wal")) > 0)
      << "the last connection checkpoints the WAL into the file";
  const auto s = MapStore::open_dir(path("data/dir"));
  const StoredMap m = s->load_map(map_id);
  EXPECT_TRUE(same_gaussians(d.segments[0].gaussians, m.gaussians));
  EXPECT_EQ(m.next_segment_id, 4u);
  EXPECT_EQ(m.next_keyframe_id, 14u);
  ASSERT_EQ(m.keyframes.size(), 2u);
  expect_same_keyframe(d.keyframes[1], m.keyframes[1], false);
  const SessionInfo si = s->session_info(ses);
  EXPECT_TRUE(si.finished);
  EXPECT_GE(si.finished_ns, si.created_ns);
  EXPECT_EQ(si.report_json, R"({"ate_m": 0.05})");
}

TEST_F(MapStoreTest, ListMapsCounts) {
  MapStore s(db_path());
  EXPECT_TRUE(s.list_maps().empty());
  const std::string a = s.create_map("alpha");
  const std::string b = s.create_map("beta");
  EXPECT_EQ(a, "map-1");
  EXPECT_EQ(b, "map-2");
  const std::string s1 = s.create_session(a);
  const std::string s2 = s.create_session(b);
  const std::string s3 = s.create_session(a);
  EXPECT_EQ(s1, "ses-1");
  EXPECT_EQ(s3, "ses-3");
  CheckpointData d;
  d.segments = {make_segment(0, 0, 10, 1), make_segment(1, 0, 5, 2)};
  d.keyframes = {make_keyframe(0, 0), make_keyframe(1, 0), make_keyframe(2, 1)};
  d.edges = {make_edge(0, 1, EdgeKind::kOdometry)};
  s.checkpoint(s1, d);
  CheckpointData e;
  e.segments = {make_segment(2, 0, 7, 3)};
  s.checkpoint(s3, e);
  const auto maps = s.list_maps();
  ASSERT_EQ(maps.size(), 2u);
  EXPECT_EQ(maps[0].id, a);
  EXPECT_EQ(maps[0].name, "alpha");
  EXPECT_EQ(maps[0].gaussians, 22u);
  EXPECT_EQ(maps[0].segments, 3u);
  EXPECT_EQ(maps[0].keyframes, 3u);
  EXPECT_EQ(maps[0].sessions, 2u);
  EXPECT_EQ(maps[0].edges, 1u);
  EXPECT_EQ(maps[0].sh_degree, 0);
  EXPECT_GE(maps[0].updated_ns, maps[0].created_ns);
  EXPECT_EQ(maps[1].id, b);
  EXPECT_EQ(maps[1].gaussians, 0u);
  EXPECT_EQ(maps[1].sessions, 1u);
  EXPECT_EQ(maps[1].sh_degree, -1);
  const auto sessions = s.list_sessions(a);
  ASSERT_EQ(sessions.size(), 2u);
  EXPECT_EQ(sessions[0].id, s1);
  EXPECT_EQ(sessions[1].id, s3);
  EXPECT_EQ(s.list_sessions(b)[0].id, s2);
}

TEST_F(MapStoreTest, BadInputIsRejectedNamingWhat) {
  MapStore s(db_path());
  const std::string map_id = s.create_map("v");
  const std::string ses = s.create_session(map_id);
  CheckpointData ok;
  ok.segments = {make_segment(0, 1, 5, 1)};
  s.checkpoint(ses, ok);
  const auto expect_error = [&](const CheckpointData& d, const std::string& text) {
    const std::string err = error_of([&] { s.checkpoint(ses, d); });
    EXPECT_NE(err.find(text), std::string::npos) << err;
    EXPECT_THROW(s.checkpoint(ses, d), std::invalid_argument);
  };
  CheckpointData d;
  d.segments = {make_segment(1, 2, 5, 1)};
  expect_error(d, "segment 1: SH degree 2, the map's is 1");
  d.segments = {make_segment(1, 1, 5, 1), make_segment(1, 1, 5, 2)};
  expect_error(d, "segment 1 appears twice");
  d.segments = {make_segment(1, 1, 5, 1)};
  d.segments[0].gaussians.opacity_logits.pop_back();
  expect_error(d, "segment 1: Gaussians: opacity_logits has 4 entries");
  d.segments = {make_segment(1, 1, 5, 1)};
  d.segments[0].gaussians.log_scales[2].x() = std::numeric_limits<float>::infinity();
  expect_error(d, "segment 1: Gaussian 2 has a non-finite log_scale");
  d.segments = {make_segment(1, 1, 5, 1)};
  d.segments[0].intrinsics->fx = 0;
  expect_error(d, "segment 1: intrinsics");
  d.segments = {make_segment(std::uint64_t(1) << 63, 1, 5, 1)};
  expect_error(d, "does not fit int64");
  d.segments.clear();
  d.keyframes = {make_keyframe(3, 0)};
  d.keyframes[0].depth[4] = -1;
  expect_error(d, "Keyframe 3: depth values must be finite and >= 0");
  d.keyframes = {make_keyframe(3, 0)};
  d.keyframes[0].T_world_camera =
      core::SE3(core::SO3(), core::Vec3(0, std::numeric_limits<double>::quiet_NaN(), 0));
  expect_error(d, "keyframe 3: pose is not finite");
  d.keyframes = {make_keyframe(3, 0), make_keyframe(3, 0)};
  expect_error(d, "keyframe 3 appears twice");
  d.keyframes.clear();
  d.edges = {make_edge(1, 2, EdgeKind::kLoop)};
  d.edges[0].information(1, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_error(d, "loop edge 1 -> 2: information matrix is not finite");
  d.edges.clear();
  d.report_json = "{not json";
  expect_error(d, "report is not valid JSON");

  EXPECT_THROW(s.checkpoint("ses-99", {}), NotFoundError);
  EXPECT_THROW(s.create_session("map-42"), NotFoundError);
  EXPECT_THROW(s.load_map("map-42"), NotFoundError);
  EXPECT_THROW(s.create_map(""), std::invalid_argument);
  EXPECT_THROW(s.finish_session(ses, "[1,"), std::invalid_argument);
  s.finish_session(ses, R"({"done": 1})");
  EXPECT_NE(error_of([&] { s.checkpoint(ses, ok); }).find("the session is finished"),
            std::string::npos);
  EXPECT_THROW(s.finish_session(ses), std::invalid_argument);
  MapStoreOptions bad;
  bad.jpeg_quality = 0;
  EXPECT_THROW(MapStore(path("x.db"), bad), std::invalid_argument);
  // Nothing of the above reached the store.
  const StoredMap m = s.load_map(map_id);
  EXPECT_EQ(m.info.gaussians, 5u);
  EXPECT_TRUE(m.keyframes.empty());
  EXPECT_TRUE(m.edges.empty());
  EXPECT_EQ(s.session_info(ses).checkpoints, 1u);
}

TEST_F(MapStoreTest, DamagedBlobsAreReportedNotLoaded) {
  std::string map_id;
  {
    MapStore s(db_path());
    map_id = s.create_map("damaged");
    const std::string ses = s.create_session(map_id);
    CheckpointData d;
    d.segments = {make_segment(0, 1, 30, 1), make_segment(1, 1, 40, 2), make_segment(2, 1, 5, 3)};
    d.keyframes = {make_keyframe(0, 0), make_keyframe(1, 0)};
    s.checkpoint(ses, d);
  }
  {
    Database db(db_path());
    // Flip a byte in the middle of segment 1's compressed Gaussians, cut keyframe 1's image.
    const auto edit = [&](const std::string& table, const std::string& column,
                          const std::string& key, const std::function<void(Blob&)>& f) {
      Statement q = db.prepare("SELECT " + column + " FROM " + table + " WHERE " + key);
      ASSERT_TRUE(q.step());
      Blob b = q.column_blob(0);
      f(b);
      Statement u = db.prepare("UPDATE " + table + " SET " + column + " = ? WHERE " + key);
      u.bind_blob(1, b);
      u.run();
    };
    edit("segments", "gaussians", "segment_id = 1", [](Blob& b) { b[b.size() / 2] ^= 0x21; });
    edit("keyframes", "image", "keyframe_id = 1", [](Blob& b) { b.resize(100); });
  }
  MapStore s(db_path());
  const std::string err = error_of([&] { s.load_map(map_id); });
  EXPECT_NE(err.find("map " + map_id + ", segment 1: "), std::string::npos) << err;
  EXPECT_THROW(s.load_map(map_id), InputError);
  EXPECT_THROW(s.export_ply(map_id, path("x.ply")), InputError);
  EXPECT_FALSE(fs::exists(path("x.ply")));

  LoadOptions skip;
  skip.skip_corrupt = true;
  const StoredMap m = s.load_map(map_id, skip);
  ASSERT_EQ(m.problems.size(), 2u);
  EXPECT_NE(m.problems[0].find("segment 1: "), std::string::npos) << m.problems[0];
  EXPECT_NE(m.problems[1].find("keyframe 1: image: damaged jpeg image"), std::string::npos)
      << m.problems[1];
  EXPECT_EQ(m.gaussians.size(), 35u);  // segments 0 and 2
  EXPECT_EQ(m.segments.size(), 2u);
  EXPECT_EQ(m.keyframes.size(), 1u);
  EXPECT_EQ(m.next_segment_id, 3u);  // the damaged one still reserves its id
  // Nothing stored was lost: the damaged rows are still there, untouched.
  Database db(db_path());
  EXPECT_EQ(db.query_int("SELECT count(*) FROM segments"), 3);
  EXPECT_EQ(db.query_int("SELECT count(*) FROM keyframes"), 2);
}

TEST_F(MapStoreTest, ExportsAreReadableByTheFileReaders) {
  MapStore s(db_path());
  const std::string map_id = s.create_map("export");
  const std::string ses = s.create_session(map_id);
  CheckpointData d;
  d.segments = {make_segment(0, 3, 120, 1), make_segment(1, 3, 80, 2)};
  // Keyframe ids and stamps in different orders: the TUM file follows the stamps.
  d.keyframes = {make_keyframe(0, 0), make_keyframe(1, 0), make_keyframe(2, 1)};
  d.keyframes[2].stamp = d.keyframes[0].stamp - 5;
  s.checkpoint(ses, d);
  EXPECT_EQ(s.export_ply(map_id, path("map.ply")), 200u);
  const Gaussians g = read_gaussian_ply(path("map.ply"));
  EXPECT_EQ(g.size(), 200u);
  EXPECT_EQ(g.sh_degree, 3);
  EXPECT_TRUE(same_gaussians(g, s.load_map(map_id).gaussians));
  EXPECT_EQ(s.export_tum(map_id, path("traj.tum")), 3u);
  const TumTrajectory t = read_tum_trajectory(path("traj.tum"));
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[0].stamp, d.keyframes[2].stamp);
  EXPECT_EQ(t[1].stamp, d.keyframes[0].stamp);
  EXPECT_LT((t[1].T_world_body.translation() - d.keyframes[0].T_world_imu.translation()).norm(),
            1e-8);
  // Two keyframes with one stamp cannot make a TUM file.
  CheckpointData dup;
  dup.keyframes = {make_keyframe(5, 1)};
  dup.keyframes[0].stamp = d.keyframes[1].stamp;
  s.checkpoint(ses, dup);
  EXPECT_THROW(s.export_tum(map_id, path("dup.tum")), std::invalid_argument);
}

TEST_F(MapStoreTest, SecondSessionExtendsAStoredMap) {
  std::string map_id, first;
  {
    MapStore s(db_path());
    map_id = s.create_map("two sessions");
    first = s.create_session(map_id, "session: 1");
    CheckpointData d;
    d.segments = {make_segment(0, 1, 30, 1), make_segment(1, 1, 20, 2)};
    d.keyframes = {make_keyframe(0, 0), make_keyframe(1, 0), make_keyframe(4, 1)};
    d.edges = {make_edge(0, 1, EdgeKind::kOdometry)};
    s.checkpoint(first, d);
    s.finish_session(first, R"({"session": 1})");
  }
  MapStore s(db_path());
  ASSERT_EQ(s.list_maps().size(), 1u);
  const StoredMap start = s.load_map(s.list_maps()[0].id);
  EXPECT_EQ(start.gaussians.size(), 50u);
  const std::string second = s.create_session(map_id, "session: 2");
  // The new session continues the numbering and re-writes segment 1 after a loop closure.
  CheckpointData d;
  SegmentRecord moved = make_segment(1, 1, 20, 2);
  for (auto& m : moved.gaussians.means)
    m.x() += 1.0f;
  d.segments = {moved, make_segment(start.next_segment_id, 1, 10, 7)};
  d.keyframes = {make_keyframe(start.next_keyframe_id, start.next_segment_id)};
  d.edges = {make_edge(1, 2, EdgeKind::kOdometry), make_edge(2, 0, EdgeKind::kLoop)};
  s.checkpoint(second, d);
  s.finish_session(second, R"({"session": 2})");

  const StoredMap m = s.load_map(map_id);
  EXPECT_EQ(m.info.sessions, 2u);
  EXPECT_EQ(m.info.gaussians, 60u);
  ASSERT_EQ(m.segments.size(), 3u);
  EXPECT_EQ(m.segments[0].session_id, first);
  EXPECT_EQ(m.segments[1].session_id, second);  // the last writer
  EXPECT_EQ(m.segments[2].id, 2u);
  EXPECT_EQ(m.gaussians.means[30].x(), moved.gaussians.means[0].x());
  EXPECT_EQ(m.keyframes.size(), 4u);
  EXPECT_EQ(m.keyframes.back().id, 5u);
  EXPECT_EQ(m.edges.size(), 3u);
  const auto sessions = s.list_sessions(map_id);
  ASSERT_EQ(sessions.size(), 2u);
  EXPECT_EQ(sessions[1].report_json, R"({"session": 2})");
  EXPECT_EQ(sessions[0].sensor_config_yaml, "session: 1");
  EXPECT_EQ(s.export_ply(map_id, path("both.ply")), 60u);
}

TEST_F(MapStoreTest, CheckpointBufferWritesEveryNSegments) {
  MapStore s(db_path());
  const std::string map_id = s.create_map("buffered");
  CheckpointBuffer buf(s, s.create_session(map_id), 2);
  EXPECT_THROW(CheckpointBuffer(s, "ses-1", 0), std::invalid_argument);
  buf.add_segment(make_segment(0, 0, 10, 1));
  buf.add_keyframe(make_keyframe(0, 0));
  buf.add_segment(make_segment(0, 0, 12, 2));  // replaces the pending one
  EXPECT_EQ(buf.pending_segments(), 1u);
  EXPECT_FALSE(buf.commit_if_due());
  EXPECT_EQ(s.map_info(map_id).segments, 0u);
  buf.add_segment(make_segment(1, 0, 5, 3));
  buf.add_edge(make_edge(0, 1, EdgeKind::kOdometry));
  EXPECT_TRUE(buf.commit_if_due());
  EXPECT_TRUE(buf.empty());
  EXPECT_EQ(s.map_info(map_id).gaussians, 17u);
  EXPECT_EQ(s.map_info(map_id).keyframes, 1u);
  // A failing flush keeps everything pending.
  SegmentRecord bad = make_segment(2, 1, 5, 4);  // wrong SH degree
  buf.add_segment(bad);
  EXPECT_THROW(buf.flush(), std::invalid_argument);
  EXPECT_EQ(buf.pending_segments(), 1u);
  buf.add_segment(make_segment(2, 0, 5, 4));
  buf.set_report(R"({"final": true})");
  EXPECT_TRUE(buf.flush());
  EXPECT_FALSE(buf.flush());
  EXPECT_EQ(buf.checkpoints(), 2u);
  EXPECT_EQ(s.session_info(buf.session_id()).report_json, R"({"final": true})");
  EXPECT_EQ(s.session_info(buf.session_id()).checkpoints, 2u);
}

// One store shared by threads (its mutex), and a second connection to the same file (SQLite's
// lock and the busy timeout): concurrent checkpoints all land.
TEST_F(MapStoreTest, ConcurrentWritersAllLand) {
  MapStore s(db_path());
  MapStore other(db_path());
  const std::string a = s.create_map("a"), b = other.create_map("b");
  const std::string sa = s.create_session(a), sb = s.create_session(b),
                    sc = other.create_session(b);
  const auto writer = [](MapStore& store, const std::string& ses, std::uint64_t first) {
    for (std::uint64_t i = 0; i < 10; ++i) {
      CheckpointData d;
      d.segments = {make_segment(first + i, 1, 200, static_cast<unsigned>(first + i))};
      d.keyframes = {make_keyframe(first + i, first + i)};
      store.checkpoint(ses, d);
    }
  };
  std::thread t1(writer, std::ref(s), sa, 0), t2(writer, std::ref(s), sb, 0),
      t3(writer, std::ref(other), sc, 100);
  t1.join();
  t2.join();
  t3.join();
  EXPECT_EQ(other.map_info(a).segments, 10u);
  EXPECT_EQ(s.map_info(b).segments, 20u);
  EXPECT_EQ(s.map_info(b).gaussians, 4000u);
  EXPECT_EQ(s.load_map(b).keyframes.size(), 20u);
}

// Not a benchmark: the stored size per Gaussian and per keyframe, printed.
TEST_F(MapStoreTest, StoredSizeIsPrinted) {
  MapStore s(db_path());
  const std::string map_id = s.create_map("size");
  const std::string ses = s.create_session(map_id);
  CheckpointData d;
  d.segments = {make_segment(0, 3, 20000, 1)};
  d.keyframes = {make_keyframe(0, 0, 320, 240)};
  s.checkpoint(ses, d);
  Database db(db_path());
  const double g = static_cast<double>(db.query_int("SELECT length(gaussians) FROM segments"));
  const double im = static_cast<double>(db.query_int("SELECT length(image) FROM keyframes"));
  const double dp = static_cast<double>(db.query_int("SELECT length(depth) FROM keyframes"));
  std::printf(
      "[ store    ] random degree-3 Gaussians: %.1f B each (raw 236); 320x240 keyframe: "
      "JPEG %.0f B, depth %.0f B (raw %d)\n",
      g / 20000, im, dp, 320 * 240 * 4);
}

}  // namespace
