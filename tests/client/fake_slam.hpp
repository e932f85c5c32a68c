// An in-process fake of the Slam service for the client tests: records what arrives,
// answers what the test configured, and checks the bearer token like the real server.
#pragma once

#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server.h>
#include <grpcpp/server_builder.h>
#include <grpcpp/server_context.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "rmgs/v1/slam.grpc.pb.h"

namespace rmgs::client::test {

class FakeSlam final : public v1::Slam::Service {
 public:
  // --- configured by the test before the calls ---
  std::string token;  // required bearer token; empty: none required
  v1::CreateSessionResponse create_response;
  // StreamSensors: sleep after reading each message (a slow server), and fail with
  // FAILED_PRECONDITION after reading this many messages (< 0: never).
  std::chrono::milliseconds read_delay{0};
  int stream_fail_after = -1;
  // WatchSession: these updates, then (hold_watch_open) wait for the client to cancel, or
  // end with watch_status.
  std::vector<v1::SessionUpdate> watch_updates;
  std::chrono::milliseconds watch_interval{1};
  bool hold_watch_open = false;
  grpc::Status watch_status = grpc::Status::OK;
  std::vector<v1::MapInfo> maps;
  std::vector<v1::ExportChunk> export_chunks;
  grpc::Status export_status = grpc::Status::OK;
  v1::SessionReport report;
  v1::SessionStatus session_status;

  // --- observed ---
  std::atomic<int> messages_read{0};
  std::atomic<bool> watch_cancelled{false};
  std::atomic<int> watch_calls{0};

  std::vector<std::string> authorizations() const {
    std::lock_guard<std::mutex> lock(mu_);
    return authorizations_;
  }
  v1::CreateSessionRequest last_create() const {
    std::lock_guard<std::mutex> lock(mu_);
    return last_create_;
  }
  std::vector<v1::StreamSensorsRequest> stream_messages() const {
    std::lock_guard<std::mutex> lock(mu_);
    return stream_messages_;
  }
  v1::FinishSessionRequest last_finish() const {
    std::lock_guard<std::mutex> lock(mu_);
    return last_finish_;
  }
  v1::ExportMapRequest last_export() const {
    std::lock_guard<std::mutex> lock(mu_);
    return last_export_;
  }

  grpc::Status CreateSession(grpc::ServerContext* ctx, const v1::CreateSessionRequest* req,
                             v1::CreateSessionResponse* resp) override {
    if (auto s = authorize(ctx); !s.ok()) return s;
    std::lock_guard<std::mutex> lock(mu_);
    last_create_ = *req;
    *resp = create_response;
    return grpc::Status::OK;
  }

  grpc::Status StreamSensors(grpc::ServerContext* ctx,
                             grpc::ServerReader<v1::StreamSensorsRequest>* reader,
                             v1::StreamSensorsResponse* resp) override {
    if (auto s = authorize(ctx); !s.ok()) return s;
    v1::StreamSensorsRequest m;
    std::uint64_t packets = 0;
    while (reader->Read(&m)) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        stream_messages_.push_back(m);
      }
      for (const auto& p : m.packets())
        packets += p.has_imu() ? static_cast<std::uint64_t>(p.imu().samples_size()) : 1;
      const int n = ++messages_read;
      if (stream_fail_after >= 0 && n >= stream_fail_after)
        return {grpc::StatusCode::FAILED_PRECONDITION, "session is finished"};
      if (read_delay.count() > 0) std::this_thread::sleep_for(read_delay);
    }
    resp->set_accepted(packets);
    resp->set_rejected(1);
    auto* r = resp->add_rejections();
    r->set_reason("imu: stamp went backwards");
    r->set_count(1);
    return grpc::Status::OK;
  }

  grpc::Status WatchSession(grpc::ServerContext* ctx, const v1::WatchSessionRequest* req,
                            grpc::ServerWriter<v1::SessionUpdate>* writer) override {
    ++watch_calls;
    if (auto s = authorize(ctx); !s.ok()) return s;
    (void)req;
    for (const auto& u : watch_updates) {
      if (!writer->Write(u)) break;
      std::this_thread::sleep_for(watch_interval);
    }
    if (hold_watch_open) {
      while (!ctx->IsCancelled())
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      watch_cancelled = true;
      return grpc::Status::CANCELLED;
    }
    return watch_status;
  }

  grpc::Status FinishSession(grpc::ServerContext* ctx, const v1::FinishSessionRequest* req,
                             v1::FinishSessionResponse* resp) override {
    if (auto s = authorize(ctx); !s.ok()) return s;
    std::lock_guard<std::mutex> lock(mu_);
    last_finish_ = *req;
    *resp->mutable_report() = report;
    return grpc::Status::OK;
  }

  grpc::Status GetSession(grpc::ServerContext* ctx, const v1::GetSessionRequest* req,
                          v1::SessionStatus* resp) override {
    if (auto s = authorize(ctx); !s.ok()) return s;
    if (req->session_id() != session_status.session_id())
      return {grpc::StatusCode::NOT_FOUND, "no session " + req->session_id()};
    *resp = session_status;
    return grpc::Status::OK;
  }

  grpc::Status ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest*,
                        v1::ListMapsResponse* resp) override {
    if (auto s = authorize(ctx); !s.ok()) return s;
    for (const auto& m : maps)
      *resp->add_maps() = m;
    return grpc::Status::OK;
  }

  grpc::Status ExportMap(grpc::ServerContext* ctx, const v1::ExportMapRequest* req,
                         grpc::ServerWriter<v1::ExportChunk>* writer) override {
    if (auto s = authorize(ctx); !s.ok()) return s;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last_export_ = *req;
    }
    for (const auto& c : export_chunks)
      if (!writer->Write(c)) break;
    return export_status;
  }

 private:
  grpc::Status authorize(grpc::ServerContext* ctx) {
    const auto& md = ctx->client_metadata();
    const auto it = md.find("authorization");
    const std::string value =
        it == md.end() ? "" : std::string(it->second.data(), it->second.size());
    {
      std::lock_guard<std::mutex> lock(mu_);
      authorizations_.push_back(value);
    }
    if (token.empty()) return grpc::Status::OK;
    if (value.empty()) return {grpc::StatusCode::UNAUTHENTICATED, "missing bearer token"};
    if (value != "Bearer " + token)
      return {grpc::StatusCode::UNAUTHENTICATED, "wrong bearer token"};
    return grpc::Status::OK;
  }

  mutable std::mutex mu_;
  std::vector<std::string> authorizations_;
  v1::CreateSessionRequest last_create_;
  std::vector<v1::StreamSensorsRequest> stream_messages_;
  v1::FinishSessionRequest last_finish_;
  v1::ExportMapRequest last_export_;
};

// A gRPC server on 127.0.0.1 with a port the system picks; shut down by the destructor.
class FakeServer {
 public:
  explicit FakeServer(grpc::Service* service) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(service);
    server_ = builder.BuildAndStart();
  }
  ~FakeServer() {
    if (server_) server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  }
  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;

  bool ok() const { return server_ != nullptr && port_ > 0; }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
};

}  // namespace rmgs::client::test
