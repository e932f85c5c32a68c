// SlamClient's unary calls and ExportMap against the in-process fake server.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.hpp"
#include "fake_slam.hpp"
#include "lib/rpc_error.hpp"
#include "lib/slam_client.hpp"
#include "lib/status_format.hpp"
#include "sensors/proto_conversion.hpp"

namespace rmgs::client {
namespace {

namespace fs = std::filesystem;
using test::FakeServer;
using test::FakeSlam;

ClientOptions options_for(const FakeServer& server, const std::string& token = "") {
  ClientOptions o;
  o.target = server.target();
  o.token = token;
  o.rpc_timeout = std::chrono::milliseconds(5000);
  return o;
}

sensors::SensorConfig sample_rig() {
  sensors::SensorConfig c;
  c.name = "test rig";
  c.has_camera = true;
  c.camera = {640, 512, 645.5, 644.25, 320.5, 255.75, {-0.1, 0.02, 0.001, -0.002, 0.0005}};
  c.T_imu_lidar = core::SE3(core::SO3::from_wxyz(0.9238795, 0.0, 0.3826834, 0.0),
                            Eigen::Vector3d(0.04165, 0.02326, -0.0284));
  c.T_imu_camera =
      core::SE3(core::SO3::from_wxyz(0.5, -0.5, 0.5, -0.5), Eigen::Vector3d(0.05, -0.01, 0.02));
  c.imu_noise = {0.01, 0.1, 0.0001, 0.001, 200.0};
  c.accel_unit = sensors::AccelUnit::kG;
  c.lidar_time_offset_ns = 1234;
  c.camera_time_offset_ns = -5678;
  c.camera_rolling_shutter_readout_ns = 30'000'000;
  c.lidar_blind_range_m = 0.5;
  return c;
}

void expect_near(const core::SE3& a, const core::SE3& b) {
  EXPECT_NEAR((a.translation() - b.translation()).norm(), 0.0, 1e-12);
  const auto qa = a.rotation().wxyz(), qb = b.rotation().wxyz();
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(qa[i], qb[i], 1e-12);
}

TEST(SlamClient, CreateSessionPassesTheSensorConfigThrough) {
  FakeSlam fake;
  fake.create_response.set_session_id("s-1");
  fake.create_response.set_map_id("m-1");
  FakeServer server(&fake);
  ASSERT_TRUE(server.ok());
  const SlamClient client(options_for(server));
  const auto rig = sample_rig();
  const SessionIds ids = client.create_session("walk", rig, TrackingMode::kLio);
  EXPECT_EQ(ids.session_id, "s-1");
  EXPECT_EQ(ids.map_id, "m-1");

  const v1::CreateSessionRequest req = fake.last_create();
  EXPECT_EQ(req.name(), "walk");
  EXPECT_EQ(req.mode(), v1::TRACKING_MODE_LIO);
  EXPECT_TRUE(req.extend_map_id().empty());
  EXPECT_FALSE(req.has_initial_pose());
  const auto& s = req.sensors();
  EXPECT_EQ(s.name(), "test rig");
  EXPECT_TRUE(s.camera_enabled());
  EXPECT_EQ(s.camera().width(), 640u);
  EXPECT_EQ(s.camera().height(), 512u);
  EXPECT_DOUBLE_EQ(s.camera().fx(), 645.5);
  EXPECT_DOUBLE_EQ(s.camera().fy(), 644.25);
  EXPECT_DOUBLE_EQ(s.camera().cx(), 320.5);
  EXPECT_DOUBLE_EQ(s.camera().cy(), 255.75);
  ASSERT_EQ(s.camera().distortion_size(), 5);
  for (int i = 0; i < 5; ++i)
    EXPECT_DOUBLE_EQ(s.camera().distortion(i), rig.camera.distortion[i]);
  EXPECT_DOUBLE_EQ(s.imu_noise().gyro_noise_density(), 0.01);
  EXPECT_DOUBLE_EQ(s.imu_noise().accel_noise_density(), 0.1);
  EXPECT_DOUBLE_EQ(s.imu_noise().gyro_bias_random_walk(), 0.0001);
  EXPECT_DOUBLE_EQ(s.imu_noise().accel_bias_random_walk(), 0.001);
  EXPECT_DOUBLE_EQ(s.imu_noise().rate_hz(), 200.0);
  EXPECT_EQ(s.accel_unit(), v1::ACCEL_UNIT_G);
  EXPECT_EQ(s.lidar_time_offset_ns(), 1234);
  EXPECT_EQ(s.camera_time_offset_ns(), -5678);
  EXPECT_DOUBLE_EQ(s.lidar_blind_range_m(), 0.5);
  EXPECT_EQ(s.camera_rolling_shutter_readout_ns(), 30'000'000);
  // And what the server would load from it is the rig sent.
  const sensors::SensorConfig back = sensors::from_proto(s);
  EXPECT_EQ(back.camera_rolling_shutter_readout_ns, 30'000'000);
  v1::SensorConfig bad = s;
  bad.set_camera_rolling_shutter_readout_ns(-1);
  EXPECT_THROW(sensors::from_proto(bad), core::InputError);
  bad.set_camera_rolling_shutter_readout_ns(2 * core::kNsPerSecond);
  EXPECT_THROW(sensors::from_proto(bad), core::InputError);
  expect_near(back.T_imu_lidar, rig.T_imu_lidar);
  expect_near(back.T_imu_camera, rig.T_imu_camera);
}

TEST(SlamClient, CreateSessionExtendingAMapSendsTheInitialPose) {
  FakeSlam fake;
  fake.create_response.set_session_id("s-2");
  fake.create_response.set_map_id("m-old");
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  const core::SE3 start(core::SO3::from_wxyz(0.0, 0.0, 0.0, 1.0), Eigen::Vector3d(1, 2, 3));
  client.create_session("again", sample_rig(), TrackingMode::kLivo, "m-old", start);
  const auto req = fake.last_create();
  EXPECT_EQ(req.mode(), v1::TRACKING_MODE_LIVO);
  EXPECT_EQ(req.extend_map_id(), "m-old");
  expect_near(sensors::from_proto(req.initial_pose(), "initial_pose"), start);
  // Without a pose: none is sent (the server then takes the session's frame for the map's).
  client.create_session("again", sample_rig(), TrackingMode::kAuto, "m-old");
  EXPECT_EQ(fake.last_create().mode(), v1::TRACKING_MODE_UNSPECIFIED);
  EXPECT_FALSE(fake.last_create().has_initial_pose());
}

TEST(SlamClient, BearerTokenArrivesInMetadata) {
  FakeSlam fake;
  fake.token = "s3cret";
  fake.create_response.set_session_id("s");
  FakeServer server(&fake);
  const SlamClient client(options_for(server, "s3cret"));
  client.create_session("x", sample_rig());
  client.list_maps();
  const auto seen = fake.authorizations();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], "Bearer s3cret");
  EXPECT_EQ(seen[1], "Bearer s3cret");
}

TEST(SlamClient, MissingTokenSurfacesAsUnauthenticated) {
  FakeSlam fake;
  fake.token = "s3cret";
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  try {
    client.create_session("x", sample_rig());
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(e.code_name(), "UNAUTHENTICATED");
    EXPECT_EQ(e.rpc(), "CreateSession");
    EXPECT_EQ(e.message(), "missing bearer token");
    EXPECT_STREQ(e.what(), "CreateSession: UNAUTHENTICATED: missing bearer token");
  }
  EXPECT_EQ(fake.authorizations().at(0), "");

  const SlamClient wrong(options_for(server, "guess"));
  try {
    wrong.list_maps();
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_STREQ(e.what(), "ListMaps: UNAUTHENTICATED: wrong bearer token");
  }
}

TEST(SlamClient, UnreachableServerIsUnavailable) {
  ClientOptions o;
  o.target = "127.0.0.1:1";  // nothing listens on port 1
  o.rpc_timeout = std::chrono::milliseconds(3000);
  const SlamClient client(o);
  try {
    client.list_maps();
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_TRUE(e.code() == grpc::StatusCode::UNAVAILABLE ||
                e.code() == grpc::StatusCode::DEADLINE_EXCEEDED)
        << e.what();
  }
}

TEST(SlamClient, GetListAndFinish) {
  FakeSlam fake;
  fake.session_status.set_session_id("s-9");
  fake.session_status.set_frames(42);
  v1::MapInfo m;
  m.set_map_id("m-a");
  m.set_name("campus");
  m.set_gaussian_count(1000);
  fake.maps = {m, m};
  fake.maps[1].set_map_id("m-b");
  fake.report.mutable_status()->set_frames(77);
  fake.report.mutable_status()->set_packets_rejected(3);
  fake.report.set_final_psnr_db(24.5);
  FakeServer server(&fake);
  const SlamClient client(options_for(server));

  EXPECT_EQ(client.get_session("s-9").frames(), 42u);
  try {
    client.get_session("nope");
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_STREQ(e.what(), "GetSession: NOT_FOUND: no session nope");
  }
  const auto maps = client.list_maps();
  ASSERT_EQ(maps.size(), 2u);
  EXPECT_EQ(maps[0].map_id(), "m-a");
  EXPECT_EQ(maps[1].map_id(), "m-b");
  const std::string table = format_map_list(maps);
  EXPECT_NE(table.find("m-b"), std::string::npos);
  EXPECT_NE(table.find("campus"), std::string::npos);

  const auto report = client.finish_session("s-9", 500);
  EXPECT_EQ(fake.last_finish().session_id(), "s-9");
  EXPECT_EQ(fake.last_finish().refinement_iterations(), 500u);
  EXPECT_EQ(report.status().frames(), 77u);
  EXPECT_EQ(summary_line("s-9", "m-a", report.status()),
            "session=s-9 map=m-a frames=77 rejected=3");
  EXPECT_NE(format_report(report).find("24.50 dB"), std::string::npos);
}

std::string random_bytes(std::size_t n) {
  std::mt19937 rng(7);
  std::string s(n, '\0');
  for (auto& c : s)
    c = static_cast<char>(rng() & 0xFF);
  return s;
}

std::vector<v1::ExportChunk> chunks_of(const std::string& data, std::size_t size) {
  std::vector<v1::ExportChunk> out;
  for (std::size_t off = 0; off < data.size(); off += size) {
    v1::ExportChunk c;
    c.set_data(data.substr(off, size));
    c.set_offset(off);
    c.set_total_bytes(data.size());
    c.set_last(off + size >= data.size());
    out.push_back(c);
  }
  return out;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("rmgs_client_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(SlamClient, ExportMapReassemblesChunksIntoTheExactFile) {
  const std::string data = random_bytes(100'003);
  FakeSlam fake;
  fake.export_chunks = chunks_of(data, 4096);
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  const fs::path dir = temp_dir("export");
  const fs::path out = dir / "map.ply";
  const auto r = client.export_map("m-1", v1::EXPORT_FORMAT_PLY, out.string(), 4096);
  EXPECT_EQ(fake.last_export().map_id(), "m-1");
  EXPECT_EQ(fake.last_export().format(), v1::EXPORT_FORMAT_PLY);
  EXPECT_EQ(fake.last_export().chunk_bytes(), 4096u);
  EXPECT_EQ(r.bytes, data.size());
  EXPECT_EQ(r.chunks, fake.export_chunks.size());
  EXPECT_EQ(read_file(out), data);
  EXPECT_FALSE(fs::exists(dir / "map.ply.part"));
  fs::remove_all(dir);
}

TEST(SlamClient, ExportMapOfAnEmptyFile) {
  FakeSlam fake;
  v1::ExportChunk c;
  c.set_last(true);
  fake.export_chunks = {c};
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  const fs::path dir = temp_dir("export_empty");
  EXPECT_EQ(client.export_map("m", v1::EXPORT_FORMAT_TUM, (dir / "t.tum").string()).bytes, 0u);
  EXPECT_TRUE(fs::exists(dir / "t.tum"));
  fs::remove_all(dir);
}

// Each broken stream: ProtocolError naming the problem, no file left behind.
void expect_export_fails(FakeSlam& fake, const std::string& expected) {
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  const fs::path dir = temp_dir("export_bad");
  const fs::path out = dir / "map.ply";
  try {
    client.export_map("m-1", v1::EXPORT_FORMAT_PLY, out.string());
    ADD_FAILURE() << "no exception for " << expected;
  } catch (const ProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "map.ply.part"));
  fs::remove_all(dir);
}

TEST(SlamClient, ExportMapRejectsAGapInOffsets) {
  FakeSlam fake;
  fake.export_chunks = chunks_of(random_bytes(10'000), 1000);
  fake.export_chunks.erase(fake.export_chunks.begin() + 3);  // bytes 3000..3999 missing
  expect_export_fails(fake, "chunk 3 starts at offset 4000, expected 3000 (a gap)");
}

TEST(SlamClient, ExportMapRejectsOverlapTruncationAndInconsistentTotals) {
  {
    FakeSlam fake;
    fake.export_chunks = chunks_of(random_bytes(5000), 1000);
    fake.export_chunks[2].set_offset(1500);
    expect_export_fails(fake, "(an overlap)");
  }
  {
    FakeSlam fake;
    fake.export_chunks = chunks_of(random_bytes(5000), 1000);
    fake.export_chunks.pop_back();  // the stream ends early, without `last`
    expect_export_fails(fake, "ended at byte 4000 of 5000 without a last chunk");
  }
  {
    FakeSlam fake;
    fake.export_chunks = chunks_of(random_bytes(5000), 1000);
    fake.export_chunks[1].set_total_bytes(6000);
    expect_export_fails(fake, "total_bytes 6000");
  }
  {
    FakeSlam fake;
    expect_export_fails(fake, "without any chunk");
  }
}

TEST(SlamClient, ExportMapServerErrorIsAnRpcError) {
  FakeSlam fake;
  fake.export_chunks = chunks_of(random_bytes(3000), 1000);
  fake.export_chunks.resize(1);
  fake.export_status = grpc::Status(grpc::StatusCode::NOT_FOUND, "no map m-x");
  FakeServer server(&fake);
  const SlamClient client(options_for(server));
  const fs::path dir = temp_dir("export_err");
  try {
    client.export_map("m-x", v1::EXPORT_FORMAT_PLY, (dir / "a.ply").string());
    FAIL() << "no exception";
  } catch (const RpcError& e) {
    EXPECT_STREQ(e.what(), "ExportMap: NOT_FOUND: no map m-x");
  }
  EXPECT_FALSE(fs::exists(dir / "a.ply.part"));
  fs::remove_all(dir);
}

TEST(ReadTokenFile, FirstLineTrimmed) {
  const fs::path dir = temp_dir("token");
  { std::ofstream(dir / "t") << "  abc.def-123 \t\r\nsecond line\n"; }
  EXPECT_EQ(read_token_file((dir / "t").string()), "abc.def-123");
  { std::ofstream(dir / "empty") << "   \nnext\n"; }
  try {
    read_token_file((dir / "empty").string());
    FAIL() << "no exception";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is empty"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "zero").close();
  EXPECT_THROW(read_token_file((dir / "zero").string()), core::InputError);
  try {
    read_token_file((dir / "missing").string());
    FAIL() << "no exception";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(StatusFormat, NamesAndCounts) {
  EXPECT_EQ(state_name(v1::SESSION_STATE_TRACKING), "tracking");
  EXPECT_EQ(human_count(1'234'567), "1.23M");
  EXPECT_EQ(human_count(12), "12");
  EXPECT_EQ(status_code_name(grpc::StatusCode::RESOURCE_EXHAUSTED), "RESOURCE_EXHAUSTED");
  v1::SessionStatus s;
  s.set_state(v1::SESSION_STATE_TRACKING);
  s.set_frames(5);
  auto* q = s.add_queues();
  q->set_name("ingest");
  q->set_depth(3);
  q->set_capacity(64);
  const std::string line = status_line(s);
  EXPECT_NE(line.find("tracking frames 5"), std::string::npos) << line;
  EXPECT_NE(line.find("ingest 3/64"), std::string::npos) << line;
  EXPECT_EQ(line.find("track p99"), std::string::npos) << "no tracking figures yet: " << line;

  // How tracking kept up (issue 19): the line shows p99 and what went wrong; the report all.
  auto* t = s.mutable_tracking();
  t->set_frames(5);
  t->set_latency_p99_ms(61.4);
  t->set_frames_late(2);
  t->set_resets(1);
  t->set_shed_level(2);
  const std::string with = status_line(s);
  EXPECT_NE(with.find("track p99 61ms late 2 resets 1 shed 2"), std::string::npos) << with;
  v1::SessionReport r;
  *r.mutable_status() = s;
  t = r.mutable_status()->mutable_tracking();
  t->set_latency_p50_ms(12.5);
  t->set_frames_dropped(3);
  t->set_optimizer_iterations_shed(40);
  t->set_keyframes_shed(4);
  t->set_shed_max_level(3);
  t->set_waited_on_mapper_ms(120.4);
  t->set_waits_on_mapper(2);
  const std::string report = format_report(r);
  EXPECT_NE(report.find("p50 12.5 / p90 0.0 / p99 61.4 / max 0.0 ms"), std::string::npos) << report;
  EXPECT_NE(report.find("5 poses, 2 late, 3 dropped, 1 resets"), std::string::npos) << report;
  EXPECT_NE(report.find("max level 3, 40 optimizer iterations, 4 keyframes"), std::string::npos)
      << report;
  EXPECT_NE(report.find("120 ms in 2 waits"), std::string::npos) << report;
}

}  // namespace
}  // namespace rmgs::client
