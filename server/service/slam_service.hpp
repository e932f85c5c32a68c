// The gRPC `Slam` service (proto/rmgs/v1/slam.proto): sessions over service::Pipeline,
// streamed sensor packets with validation and backpressure, status, finishing with the
// report, and the stored maps.
//
// Maps live in the map store (storage::MapStore, DATA_DIR/rmgs.db): every session is a
// new map or extends a stored one, whose segments and keyframes are checkpointed every
// `checkpoint_every_segments` segments while it runs, and whose optimized Gaussians and
// report are written when it finishes (or at a graceful shutdown). Each session's outputs
// as rmgs-map writes them (report.json, heldout.md, views/*.png, ...) go to
// DATA_DIR/sessions/<session_id>/.
//
// Extending (CreateSession.extend_map_id): the stored map's Gaussians and keyframes are
// loaded into the new session's optimizer, its ids continue the map's, and its frames are
// moved into the map's frame by initial_pose (the first IMU pose in the map; absent: the
// session's world frame is the map's). One running session per map (FAILED_PRECONDITION
// for a second). At the end the whole map, old segments included, is re-written with
// the optimized Gaussians.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "rmgs/v1/slam.grpc.pb.h"
#include "service/server_config.hpp"
#include "service/session_registry.hpp"
#include "storage/map_store.hpp"

namespace rmgs::service {

class SlamService final : public v1::Slam::Service {
 public:
  // `token` empty: no authentication. Opens (or creates) the store in DATA_DIR
  // (core::InputError if it cannot).
  SlamService(ServerConfig config, std::string token);

  grpc::Status CreateSession(grpc::ServerContext* ctx, const v1::CreateSessionRequest* req,
                             v1::CreateSessionResponse* resp) override;
  grpc::Status StreamSensors(grpc::ServerContext* ctx,
                             grpc::ServerReader<v1::StreamSensorsRequest>* reader,
                             v1::StreamSensorsResponse* resp) override;
  grpc::Status WatchSession(grpc::ServerContext* ctx, const v1::WatchSessionRequest* req,
                            grpc::ServerWriter<v1::SessionUpdate>* writer) override;
  grpc::Status FinishSession(grpc::ServerContext* ctx, const v1::FinishSessionRequest* req,
                             v1::FinishSessionResponse* resp) override;
  grpc::Status GetSession(grpc::ServerContext* ctx, const v1::GetSessionRequest* req,
                          v1::SessionStatus* resp) override;
  grpc::Status ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest* req,
                        v1::ListMapsResponse* resp) override;
  grpc::Status ExportMap(grpc::ServerContext* ctx, const v1::ExportMapRequest* req,
                         grpc::ServerWriter<v1::ExportChunk>* writer) override;

  // Shutdown: new calls get UNAVAILABLE from here on.
  void begin_shutdown() { shutting_down_ = true; }
  // Finishes every running session without refinement and stores its map (the
  // checkpoint of a graceful shutdown). Returns how many it stored.
  int checkpoint_running_sessions();

  const ServerConfig& config() const { return config_; }
  SessionRegistry& sessions() { return sessions_; }

 private:
  grpc::Status admit(const grpc::ServerContext* ctx) const;  // auth + shutdown
  // Finishes `s` (once; later calls return the stored outcome) with `refine`.
  grpc::Status finish(Session& s, const mapping::RefineBudget& refine);
  std::string session_dir(const std::string& session_id) const;

  ServerConfig config_;
  std::string token_;
  SessionRegistry sessions_;
  std::unique_ptr<storage::MapStore> store_;
  std::atomic<bool> shutting_down_{false};
};

}  // namespace rmgs::service
