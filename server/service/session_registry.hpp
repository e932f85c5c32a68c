// The server's sessions: each a Pipeline with its ids, name and outcome. Thread-safe. A
// cap on concurrent (not yet finished) sessions; finished ones stay listed with their
// report until the server stops.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "service/pipeline.hpp"
#include "storage/checkpoint_buffer.hpp"

namespace rmgs::service {

struct Session {
  std::string id, map_id, name;
  std::int64_t created_ns = 0;
  std::unique_ptr<Pipeline> pipeline;  // set right after create()
  // Client activity, for finishing abandoned sessions: streams open now, and when the last
  // one ended or the session was created (steady clock, ns).
  std::atomic<int> open_streams{0};
  std::atomic<std::int64_t> last_activity_ns{0};
  // Segments and keyframes written to the map store every few segments (mapper thread
  // while live, then the finisher).
  std::mutex checkpoint_mutex;
  std::unique_ptr<storage::CheckpointBuffer> checkpoints;
  std::map<std::uint32_t, storage::SegmentRecord> segment_meta;  // without Gaussians
  // One finisher at a time; set once finished (the report's JSON) or failed.
  std::mutex finish_mutex;
  std::atomic<bool> finished{false};
  std::string report_json;
  std::string finished_by;  // "client", "idle" (no stream for idle_finish_s), "shutdown"
  double final_psnr_db = 0;
  double duration_s = 0, processing_s = 0;
  PipelineStatus final_status;  // the status when it finished
};

class SessionRegistry {
 public:
  explicit SessionRegistry(int max_active) : max_active_(max_active) {}

  // Registers a new session (no pipeline yet) under the given ids; nullptr when
  // max_active sessions are running (the caller answers RESOURCE_EXHAUSTED).
  std::shared_ptr<Session> create(const std::string& name, const std::string& session_id,
                                  const std::string& map_id);
  // Forgets a session whose set-up failed.
  void remove(const std::string& id);
  std::shared_ptr<Session> find(const std::string& id) const;
  std::vector<std::shared_ptr<Session>> all() const;
  int active() const;
  int max_active() const { return max_active_; }
  // Marks a session finished (it no longer counts against the cap, its map is released).
  void mark_finished(Session& s);
  // One running session per stored map: false when `map_id` is claimed already. A claim
  // ends when the session with that map finishes or is removed, or by release_map().
  bool claim_map(const std::string& map_id);
  void release_map(const std::string& map_id);

 private:
  const int max_active_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::set<std::string> claimed_maps_;
};

}  // namespace rmgs::service
