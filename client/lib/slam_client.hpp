// A connection to an RMGS server (the Slam service of proto/rmgs/v1/slam.proto): the
// channel, the stub, the bearer token and the deadlines, and the unary calls. Streaming
// calls live in SensorStream (sensor_stream.hpp) and SessionWatcher (session_watcher.hpp).
//
// Every call that fails throws RpcError (rpc_error.hpp) with the gRPC code and the server's
// message; a server that breaks the wire contract makes a call throw ProtocolError.
// A SlamClient may be shared by threads: each call uses its own context.
//
// The channel is plaintext HTTP/2 (grpc::InsecureChannelCredentials): the bearer token
// travels in the clear, so use it on a trusted network or behind a TLS-terminating proxy,
// or pass a channel with TLS credentials to the second constructor.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "rmgs/v1/slam.grpc.pb.h"
#include "sensors/sensor_config.hpp"

namespace grpc {
class ChannelInterface;
class ClientContext;
}  // namespace grpc

namespace rmgs::client {

struct ClientOptions {
  std::string target;  // "host:port" of the server
  // Sent as metadata `authorization: Bearer <token>` on every RPC; empty: no metadata.
  std::string token;
  // Deadlines; zero or negative: none. Streaming calls (StreamSensors, WatchSession) have
  // none, they last as long as the data or the session.
  std::chrono::milliseconds rpc_timeout{30'000};        // CreateSession, GetSession, ListMaps
  std::chrono::milliseconds finish_timeout{3'600'000};  // FinishSession: includes refinement
  std::chrono::milliseconds export_timeout{600'000};    // ExportMap: the whole transfer
};

// The token of a token file: its first line without surrounding whitespace. Throws
// core::InputError naming the file when it cannot be read or that line is empty.
std::string read_token_file(const std::string& path);

enum class TrackingMode {
  kAuto,  // LIVO when the sensor config has a camera, else LIO (the server decides)
  kLio,   // LiDAR-inertial
  kLivo,  // LiDAR-inertial-visual
};

// Parses "auto", "lio" or "livo"; throws core::InputError otherwise.
TrackingMode parse_tracking_mode(const std::string& text);

struct SessionIds {
  std::string session_id;
  std::string map_id;
};

struct ExportResult {
  std::uint64_t bytes = 0;   // size of the written file
  std::uint64_t chunks = 0;  // messages received
};

// Parses "ply" or "tum"; throws core::InputError otherwise.
v1::ExportFormat parse_export_format(const std::string& text);

// The largest message the client's own channel accepts (an ExportMap chunk and its framing).
constexpr int kMaxReceiveMessageBytes = 80 << 20;

class SlamClient {
 public:
  // Creates a plaintext channel to options.target (connected at the first call) that
  // accepts messages up to kMaxReceiveMessageBytes.
  explicit SlamClient(ClientOptions options);
  // Uses `channel` (custom credentials, in-process servers); options.target is ignored.
  SlamClient(std::shared_ptr<grpc::ChannelInterface> channel, ClientOptions options);
  ~SlamClient();
  SlamClient(const SlamClient&) = delete;
  SlamClient& operator=(const SlamClient&) = delete;

  // Opens a session with the rig's calibration (sent as sensors::to_proto(sensors)).
  // extend_map_id empty: a new map. With extend_map_id, initial_pose is the first IMU pose
  // in the stored map's world frame (not given: the session's world frame is the map's);
  // without it, initial_pose is ignored. Returns the server's ids; throws RpcError
  // (INVALID_ARGUMENT for a bad config, NOT_FOUND for an unknown map, RESOURCE_EXHAUSTED at the
  // session cap, ...).
  SessionIds create_session(const std::string& name, const sensors::SensorConfig& sensors,
                            TrackingMode mode = TrackingMode::kAuto,
                            const std::string& extend_map_id = "",
                            const std::optional<core::SE3>& initial_pose = std::nullopt) const;

  // The session's current status. Throws RpcError (NOT_FOUND for an unknown id).
  v1::SessionStatus get_session(const std::string& session_id) const;

  // The stored maps, in the server's order.
  std::vector<v1::MapInfo> list_maps() const;

  // Downloads a stored map as a file: chunks are written at their offsets into
  // `path`.part, which is renamed to `path` once the last chunk has arrived. Each chunk
  // must start where the previous one ended (no gap, no overlap), carry the same
  // total_bytes, and the stream must end with `last` set after exactly total_bytes bytes;
  // otherwise ProtocolError (the call is cancelled). On any error the partial file is
  // removed and `path` is left untouched. chunk_bytes 0: the server's default (1 MiB).
  // Throws core::InputError when the file cannot be written.
  ExportResult export_map(const std::string& map_id, v1::ExportFormat format,
                          const std::string& path, std::uint32_t chunk_bytes = 0) const;

  // Flushes the session's queues, runs the final refinement (0 iterations: the server's
  // default), stores the map and returns the report. Blocks until then (finish_timeout).
  v1::SessionReport finish_session(const std::string& session_id,
                                   std::uint32_t refinement_iterations = 0) const;

  // For SensorStream and SessionWatcher: the stub (thread-safe) and a context prepared
  // with the authorization metadata and, when timeout > 0, a deadline.
  v1::Slam::StubInterface& stub() const { return *stub_; }
  void prepare(grpc::ClientContext& context, std::chrono::milliseconds timeout) const;
  const ClientOptions& options() const { return options_; }

 private:
  ClientOptions options_;
  std::shared_ptr<grpc::ChannelInterface> channel_;
  std::unique_ptr<v1::Slam::StubInterface> stub_;
};

}  // namespace rmgs::client
