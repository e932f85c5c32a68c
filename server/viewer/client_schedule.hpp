// What one WebSocket client gets next (web/PROTOCOL.md "Scheduling"): it remembers the
// version of each tile it has sent this client; against the latest PublishedState, the
// pending frames are the status (when newer), the trajectory (when newer) and every tile
// whose version is newer than the one sent. pick() returns the first of: status,
// trajectory, the pending tile nearest the focus (the current camera position), taken
// from the state at the moment of the pick, and marks it sent. Tiles go in sweeps: a tile
// sent in the current sweep waits until every other pending tile has been sent once, so
// tiles that keep changing near the camera cannot starve the far ones. So a client that sends
// slowly skips intermediate versions: it never holds more than one pending entry per tile
// and never a backlog. The socket side (ws_session.hpp) calls pick() only while its
// send-buffer is under the cap.
//
// Also the latency figure: acks of (tile, version) against the change time of that
// version. Single-threaded (the client's I/O thread).
#pragma once

#include <cstdint>
#include <deque>
#include <nlohmann/json.hpp>
#include <optional>
#include <unordered_map>

#include "viewer/publisher.hpp"

namespace rmgs::viewer {

struct PickedFrame {
  enum class Kind { kStatus, kTrajectory, kTile };
  Kind kind = Kind::kStatus;
  TileFrame frame;  // the bytes to send, one binary message
  storage::TileKey key;
  std::uint32_t version = 0;  // tiles
};

struct LatencyStats {
  std::size_t count = 0;
  double p50_ms = 0, p95_ms = 0, max_ms = 0;
};

class ClientSchedule {
 public:
  // Forgets what was sent (a new subscription: the client drops its tiles).
  void reset();

  // The next frame for `state`, marked sent; nullopt when nothing is pending.
  std::optional<PickedFrame> pick(const PublishedState& state, Clock::time_point now);
  // How many tiles are pending against `state` (at most its number of tiles).
  std::size_t pending_tiles(const PublishedState& state) const;

  // An ack of (key, version); acks of versions not sent, or acked twice, are ignored.
  void ack(const storage::TileKey& key, std::uint32_t version, Clock::time_point now);
  LatencyStats latency() const;

  std::uint64_t tiles_sent() const { return tiles_sent_; }

 private:
  struct Sent {
    std::uint32_t version = 0;
    Clock::time_point changed_at;
    bool acked = false;
    std::uint64_t sweep = 0;  // the sweep it was last sent in
  };
  bool pending(const storage::TileKey& key, const TileEntry& e) const;

  std::uint64_t status_sent_ = 0, trajectory_sent_ = 0;  // generations
  std::uint64_t sweep_ = 1;
  std::unordered_map<storage::TileKey, Sent, storage::TileKeyHash> sent_;
  std::deque<double> latencies_ms_;  // the most recent kLatencyWindow acks
  std::uint64_t tiles_sent_ = 0;
  static constexpr std::size_t kLatencyWindow = 4096;
};

}  // namespace rmgs::viewer
