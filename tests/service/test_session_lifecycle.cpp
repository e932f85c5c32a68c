// Session lifecycle over loopback: a client that disconnects mid-stream leaves its session
// open and resumable (a new stream continues it, stamps must go on); a session nobody
// streams to is finished after idle_finish_s (report says "idle"); extending a stored map
// is refused with the right code while its map is in use, for an unknown map, for a
// tracking-only session, and for an initial pose without a map.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "service_fixture.hpp"

namespace {

using namespace rmgs;
using namespace rmgs_service_test;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;
constexpr std::int64_t kDt = 5'000'000;  // 200 Hz

v1::StreamSensorsRequest imu_batch(const std::string& id, int from, int to) {
  v1::StreamSensorsRequest msg;
  msg.set_session_id(id);
  for (int i = from; i < to; ++i)
    *msg.add_packets() = imu(kT0 + i * kDt);
  return msg;
}

v1::SensorConfig camera_rig() {
  sensors::SensorConfig c = sensors::from_proto(lidar_rig());
  c.has_camera = true;
  c.camera.width = 64;
  c.camera.height = 48;
  c.camera.fx = c.camera.fy = 50;
  c.camera.cx = 32;
  c.camera.cy = 24;
  return sensors::to_proto(c);
}

grpc::StatusCode create_extending(v1::Slam::Stub& stub, const std::string& map,
                                  const v1::SensorConfig& rig, bool with_pose = false) {
  grpc::ClientContext ctx;
  v1::CreateSessionRequest req;
  req.set_name("extend");
  *req.mutable_sensors() = rig;
  req.set_extend_map_id(map);
  if (with_pose) *req.mutable_initial_pose() = sensors::to_proto(core::SE3());
  v1::CreateSessionResponse resp;
  return stub.CreateSession(&ctx, req, &resp).error_code();
}

TEST_F(ServiceFixture, ADisconnectedClientCanResumeItsSession) {
  start("");
  const std::string id = create();
  {
    // The first client sends 100 samples and vanishes without closing its stream.
    grpc::ClientContext ctx;
    v1::StreamSensorsResponse resp;
    auto w = stub_->StreamSensors(&ctx, &resp);
    ASSERT_TRUE(w->Write(imu_batch(id, 0, 100)));
    for (int i = 0; i < 200 && get(id).packets_accepted() < 100; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ctx.TryCancel();
    EXPECT_EQ(w->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  v1::SessionStatus s = get(id);
  EXPECT_EQ(s.packets_accepted(), 100u);
  EXPECT_NE(s.state(), v1::SESSION_STATE_FINISHED);
  EXPECT_NE(s.state(), v1::SESSION_STATE_FAILED);

  // A new stream goes on where the first stopped; a packet from before is refused.
  grpc::ClientContext ctx;
  v1::StreamSensorsResponse resp;
  auto w = stub_->StreamSensors(&ctx, &resp);
  v1::StreamSensorsRequest msg = imu_batch(id, 100, 200);
  *msg.add_packets() = imu(kT0 + 50 * kDt);
  ASSERT_TRUE(w->Write(msg));
  ASSERT_TRUE(w->WritesDone());
  const grpc::Status st = w->Finish();
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.accepted(), 100u);
  EXPECT_EQ(resp.rejected(), 1u);
  EXPECT_EQ(get(id).packets_accepted(), 200u);
}

TEST_F(ServiceFixture, AnAbandonedSessionIsFinishedAfterTheIdleTimeout) {
  start("", 4, [](service::ServerConfig& c) {
    c.idle_finish_s = 0.5;
    c.finish_refine_s = 0;
  });
  const std::string id = create();
  {
    grpc::ClientContext ctx;
    v1::StreamSensorsResponse resp;
    auto w = stub_->StreamSensors(&ctx, &resp);
    ASSERT_TRUE(w->Write(imu_batch(id, 0, 400)));  // 2 s: the IMU initializes
    ASSERT_TRUE(w->WritesDone());
    ASSERT_TRUE(w->Finish().ok());
  }
  // The state, the finished mark and the cap's count are set one after another: wait for all
  // three (bounded; 30 s leaves room for a loaded shared machine).
  v1::SessionStatus s;
  for (int i = 0; i < 600; ++i) {
    s = get(id);
    const bool ended =
        s.state() == v1::SESSION_STATE_FINISHED || s.state() == v1::SESSION_STATE_FAILED;
    if (ended && service_->sessions().find(id)->finished && service_->sessions().active() == 0)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // IMU only: the front-end makes no frame, so the session ends failed, but it ends.
  EXPECT_TRUE(s.state() == v1::SESSION_STATE_FINISHED || s.state() == v1::SESSION_STATE_FAILED)
      << v1::SessionState_Name(s.state());
  EXPECT_TRUE(service_->sessions().find(id)->finished);
  EXPECT_EQ(service_->sessions().find(id)->finished_by, "idle");
  // The cap no longer counts it.
  EXPECT_EQ(service_->sessions().active(), 0);
}

TEST_F(ServiceFixture, AStreamingSessionIsNotFinishedAsIdle) {
  start("", 4, [](service::ServerConfig& c) { c.idle_finish_s = 0.3; });
  const std::string id = create();
  grpc::ClientContext ctx;
  v1::StreamSensorsResponse resp;
  auto w = stub_->StreamSensors(&ctx, &resp);
  ASSERT_TRUE(w->Write(imu_batch(id, 0, 10)));
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // open, but silent
  EXPECT_FALSE(service_->sessions().find(id)->finished);
  ASSERT_TRUE(w->WritesDone());
  ASSERT_TRUE(w->Finish().ok());
}

TEST_F(ServiceFixture, ExtendingAMapIsRefusedWithTheRightCode) {
  start("");
  const std::string id = create();
  const std::string map = service_->sessions().find(id)->map_id;
  EXPECT_EQ(create_extending(*stub_, "map-nope", camera_rig()), grpc::StatusCode::NOT_FOUND);
  // Its own session still runs on it.
  EXPECT_EQ(create_extending(*stub_, map, camera_rig()), grpc::StatusCode::FAILED_PRECONDITION);
  // An initial pose needs a map to be in.
  grpc::ClientContext ctx;
  v1::CreateSessionRequest req;
  *req.mutable_sensors() = lidar_rig();
  *req.mutable_initial_pose() = sensors::to_proto(core::SE3());
  v1::CreateSessionResponse resp;
  EXPECT_EQ(stub_->CreateSession(&ctx, req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  // Once the session is finished the map is free, but a LiDAR-only session does not map.
  grpc::ClientContext fctx;
  v1::FinishSessionRequest f;
  f.set_session_id(id);
  v1::FinishSessionResponse fr;
  stub_->FinishSession(&fctx, f, &fr);  // fails: no frame; the map is released either way
  EXPECT_EQ(create_extending(*stub_, map, lidar_rig(), true), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(service_->sessions().active(), 0);  // nothing left half-created
}

}  // namespace
