// The gRPC `Slam` service (proto/rmgs/v1/slam.proto): sessions over service::Pipeline,
// streamed sensor packets with validation and backpressure, status, finishing with the
// report, and the stored maps. Requests reach it parsed by SlamWire (slam_wire.hpp), and
// the statuses it returns leave without server-side paths.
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
//
// A client that disconnects mid-stream leaves its session open and resumable: another
// StreamSensors call naming it goes on (packets must continue the stamp order), and what
// was checkpointed stays stored. A session nobody streams to for idle_finish_s is finished
// as FinishSession would (report finished_by "idle"); a SIGTERM finishes running sessions
// without refinement ("shutdown").
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <string>
#include <thread>

#include "service/server_config.hpp"
#include "service/session_registry.hpp"
#include "service/slam_wire.hpp"
#include "storage/map_store.hpp"

namespace rmgs::service {

class SlamService final : public SlamWire {
 public:
  // `token` empty: no authentication. Opens (or creates) the store in DATA_DIR
  // (core::InputError if it cannot).
  SlamService(ServerConfig config, std::string token);
  // Stops the idle finisher; sessions still running are abandoned (their checkpoints stay).
  ~SlamService() override;

  grpc::Status CreateSession(grpc::ServerContext* ctx, const v1::CreateSessionRequest* req,
                             v1::CreateSessionResponse* resp) override;
  grpc::Status StreamSensors(grpc::ServerContext* ctx, SensorRequestStream& stream,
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
  // Finishes (with the default refinement) every session that has had no open stream for
  // idle_finish_s; returns how many. A thread calls it about every second when
  // idle_finish_s > 0.
  int finish_idle_sessions();

  const ServerConfig& config() const { return config_; }
  SessionRegistry& sessions() { return sessions_; }
  // The map store (thread-safe), e.g. for the viewer's catalog; lives as long as the service.
  storage::MapStore& store() { return *store_; }

 private:
  // Auth and shutdown; SlamWire asks before it parses a request.
  grpc::Status admit(const grpc::ServerContext* ctx) const override;
  // Finishes `s` (once; later calls return the stored outcome) with `refine`.
  // `by` goes to the report (Session::finished_by).
  grpc::Status finish(Session& s, const mapping::RefineBudget& refine, const char* by);
  void finish_idle_loop();
  std::string session_dir(const std::string& session_id) const;

  ServerConfig config_;
  std::string token_;
  SessionRegistry sessions_;
  std::unique_ptr<storage::MapStore> store_;
  std::atomic<bool> shutting_down_{false};
  std::mutex idle_mutex_;
  std::condition_variable idle_cv_;
  bool stopping_ = false;
  std::thread idle_finisher_;
};

}  // namespace rmgs::service
