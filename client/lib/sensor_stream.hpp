// One StreamSensors call: sensor packets pushed in stamp order, batched into
// StreamSensorsRequest messages, with the server's flow control as backpressure.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "lib/slam_client.hpp"
#include "rmgs/v1/slam.grpc.pb.h"
#include "sensors/types.hpp"

namespace rmgs::client {

struct StreamOptions {
  // A message is sent when it holds this many packets (an IMU sample counts as one) ...
  std::size_t max_packets_per_message = 256;
  // ... or this many serialized packet bytes; a packet larger than this goes alone. Keep
  // it well below the server's message limit (gRPC's default is 4 MiB): a message over
  // that limit ends the call with RESOURCE_EXHAUSTED (e.g. one raw 1280x1024 RGB image).
  std::size_t max_bytes_per_message = 1u << 20;
  // ... or when, at a push, its first packet has waited this long (wall time). Live
  // pacing pushes often, so this bounds the added latency; flush() sends at once.
  std::chrono::milliseconds max_delay{20};
};

struct StreamStats {
  std::uint64_t packets = 0;   // pushed
  std::uint64_t messages = 0;  // sent
  std::uint64_t bytes = 0;     // serialized message bytes sent
  // Wall time spent inside gRPC's Write, i.e. waiting for the server (backpressure).
  std::chrono::nanoseconds blocked{0};
};

// Not thread-safe: one thread pushes and closes. The SlamClient must outlive the stream.
//
// Packets are converted with sensors::to_proto and sent in push order; consecutive IMU
// samples with the same accel unit travel as one ImuBatch packet. The first message
// carries session_id (close() sends one, empty, if nothing was pushed). The client holds
// at most one unsent message; push() blocks while gRPC's Write blocks, which is when the
// server stops reading (its ingest queue is full, HTTP/2 flow control), so memory stays
// bounded at any stream length.
//
// If the server ends the call early (FAILED_PRECONDITION for a finished session,
// NOT_FOUND, UNAUTHENTICATED, ...) the next push, flush or close throws RpcError with its
// status; the stream is then closed. Destroying an open stream cancels the call.
class SensorStream {
 public:
  SensorStream(const SlamClient& client, std::string session_id, StreamOptions options = {});
  ~SensorStream();
  SensorStream(const SensorStream&) = delete;
  SensorStream& operator=(const SensorStream&) = delete;

  // Queues the packet, sending the pending message first or after as the limits say.
  // May block (backpressure). Throws RpcError / ProtocolError if the call failed,
  // std::logic_error after close().
  void push(const sensors::SensorPacket& packet);
  // Sends the pending message, if any (may block).
  void flush();
  // Sends what is pending, half-closes, and waits for the server's answer (every packet
  // it read is counted there). Throws RpcError on a non-OK status. Call once.
  v1::StreamSensorsResponse close();

  bool closed() const { return closed_; }
  const StreamStats& stats() const { return stats_; }
  const std::string& session_id() const { return session_id_; }

 private:
  void add(v1::SensorPacket&& packet, std::size_t bytes);
  void send_pending();
  [[noreturn]] void fail_after_write();

  std::string session_id_;
  StreamOptions options_;
  struct Call;
  std::unique_ptr<Call> call_;
  v1::StreamSensorsRequest pending_;
  std::size_t pending_packets_ = 0;
  std::size_t pending_bytes_ = 0;
  std::chrono::steady_clock::time_point pending_since_;
  bool closed_ = false;
  StreamStats stats_;
};

}  // namespace rmgs::client
