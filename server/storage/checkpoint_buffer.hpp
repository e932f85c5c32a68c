// CheckpointBuffer: what a session produced since its last checkpoint, written to the
// MapStore every N segments (DESIGN.md §6: "a session checkpoints every few segments in one
// transaction, so a crash loses at most the work since the last checkpoint").
//
// Items are keyed like the store's rows: adding a segment, keyframe or edge that is already
// pending replaces it (a segment re-optimized before its first checkpoint is written once).
// Owned by one thread (not thread-safe); the store itself may be shared.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>

#include "storage/map_store.hpp"

namespace rmgs::storage {

class CheckpointBuffer {
 public:
  // `every_segments` >= 1 (else std::invalid_argument): commit_if_due() checkpoints once
  // that many distinct segments are pending. The store must outlive the buffer.
  CheckpointBuffer(MapStore& store, std::string session_id, std::size_t every_segments);

  void add_segment(SegmentRecord segment);
  void add_keyframe(map::Keyframe keyframe);
  void add_edge(PoseGraphEdge edge);
  void set_report(std::string report_json);

  // Checkpoints when `every_segments` segments are pending; true when it did.
  bool commit_if_due();
  // Checkpoints everything pending (nothing pending: no-op, false). On an exception the
  // pending items stay, so the caller may fix the cause and flush again.
  bool flush();

  std::size_t pending_segments() const { return segments_.size(); }
  std::size_t pending_keyframes() const { return keyframes_.size(); }
  std::size_t pending_edges() const { return edges_.size(); }
  bool empty() const {
    return segments_.empty() && keyframes_.empty() && edges_.empty() && !report_;
  }
  std::uint64_t checkpoints() const { return checkpoints_; }  // written by this buffer
  const std::string& session_id() const { return session_id_; }

 private:
  MapStore& store_;
  std::string session_id_;
  std::size_t every_;
  std::map<std::uint64_t, SegmentRecord> segments_;
  std::map<std::uint64_t, map::Keyframe> keyframes_;
  std::map<std::tuple<std::uint64_t, std::uint64_t, int>, PoseGraphEdge> edges_;
  std::optional<std::string> report_;
  std::uint64_t checkpoints_ = 0;
};

}  // namespace rmgs::storage
