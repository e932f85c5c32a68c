// The in-process Slam service over loopback for the service tests: a server on a free
// 127.0.0.1 port with a fresh data dir, a stub, and small packet builders.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "rmgs/v1/slam.grpc.pb.h"
#include "sensors/proto_conversion.hpp"
#include "service/slam_service.hpp"

namespace rmgs_service_test {

using namespace rmgs;

// A LiDAR-inertial rig (no camera): sessions track without mapping, so the test is cheap.
inline v1::SensorConfig lidar_rig() {
  sensors::SensorConfig c;
  c.name = "test-lio";
  c.has_camera = false;
  c.imu_noise = {0.01, 0.1, 1e-4, 1e-4, 200};
  c.accel_unit = sensors::AccelUnit::kMetersPerSecond2;
  return sensors::to_proto(c);
}

class ServiceFixture : public ::testing::Test {
 protected:
  // `adjust` may change the config before the service starts.
  void start(const std::string& token, int max_sessions = 4,
             const std::function<void(service::ServerConfig&)>& adjust = {}) {
    dir_ = std::filesystem::temp_directory_path() /
           ("rmgs_test_service_" + std::to_string(::getpid()) + "_" + std::to_string(++n_));
    std::filesystem::remove_all(dir_);
    service::ServerConfig cfg;
    cfg.data_dir = dir_.string();
    cfg.max_sessions = max_sessions;
    if (adjust) adjust(cfg);
    service_ = std::make_unique<service::SlamService>(cfg, token);
    grpc::ServerBuilder b;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    b.RegisterService(service_.get());
    server_ = b.BuildAndStart();
    ASSERT_TRUE(server_ && port_ > 0);
    stub_ = v1::Slam::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                                  grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    if (server_) server_->Shutdown();
    server_.reset();
    service_.reset();
    std::filesystem::remove_all(dir_);
  }
  grpc::ClientContext* with_token(grpc::ClientContext* ctx, const char* token) {
    if (token) ctx->AddMetadata("authorization", std::string("Bearer ") + token);
    return ctx;
  }
  v1::SessionStatus get(const std::string& id) {
    grpc::ClientContext ctx;
    v1::GetSessionRequest g;
    g.set_session_id(id);
    v1::SessionStatus s;
    const grpc::Status st = stub_->GetSession(&ctx, g, &s);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s;
  }
  std::string create(grpc::StatusCode want = grpc::StatusCode::OK, const char* token = nullptr) {
    grpc::ClientContext ctx;
    if (token) ctx.AddMetadata("authorization", std::string("Bearer ") + token);
    v1::CreateSessionRequest req;
    req.set_name("t");
    *req.mutable_sensors() = lidar_rig();
    v1::CreateSessionResponse resp;
    const grpc::Status st = stub_->CreateSession(&ctx, req, &resp);
    EXPECT_EQ(st.error_code(), want) << st.error_message();
    return resp.session_id();
  }

  static inline int n_ = 0;
  std::filesystem::path dir_;
  int port_ = 0;  // the server's, on 127.0.0.1
  std::unique_ptr<service::SlamService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::Slam::Stub> stub_;
};

inline v1::SensorPacket imu(std::int64_t stamp) {
  v1::SensorPacket p;
  auto* s = p.mutable_imu()->add_samples();
  s->set_stamp_ns(stamp);
  s->mutable_linear_acceleration()->set_z(9.81);
  p.mutable_imu()->set_accel_unit(v1::ACCEL_UNIT_MPS2);
  return p;
}

}  // namespace rmgs_service_test
