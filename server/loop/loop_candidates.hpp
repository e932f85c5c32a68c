// Loop-closure candidate search (PAPER.md Sec. III-D): historical loopframes near the
// current one in space, far enough from it in time and in index. Loopframes of a stored map
// (an earlier session) are candidates too; their stamps and indices belong to another
// session, so they are never excluded by time or index.
//
// The positions (world frame, metres: a loopframe's position, e.g. its IMU or camera
// centre, the same kind for all) are kept in a k-d tree (PCL's KdTreeFLANN, the library
// the module already links for its neighbour searches) that is rebuilt lazily at the first
// query after an add or a position update: loopframes arrive one per segment and pose-graph
// corrections move many at once, so a rebuild (O(n log n) for n loopframes, well under a
// millisecond for thousands) is simpler and no slower than incremental updates.
//
// Not thread-safe, queries included (the lazy rebuild): one owner, the loop-closure thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"

namespace rmgs::loop {

struct Loopframe {
  std::uint64_t id = 0;     // keyframe id of the loopframe (unique over live and stored)
  std::uint64_t index = 0;  // 0, 1, 2, ... in the order loopframes were created in a session
  core::TimeNs stamp = 0;   // ns since the Unix epoch
  core::Vec3 position_world = core::Vec3::Zero();  // metres
  bool stored = false;                             // from a stored map of an earlier session
};

// Defaults: the paper gives none; radius and time gap are LIO-SAM's loop-search defaults
// (historyKeyframeSearchRadius 15 m, historyKeyframeSearchTimeDiff 30 s).
struct CandidateQuery {
  double radius_m = 15.0;  // candidates lie within this distance of the current position
  // Live loopframes whose index differs from the current one's by at most this are skipped
  // (the most recent ones, which share its drift and its map).
  std::size_t skip_recent_count = 5;
  // Live loopframes whose stamp is within this many seconds of the current one are skipped.
  double min_time_gap_s = 30.0;
  std::size_t max_candidates = 0;  // keep the nearest this many; 0 = all
  // Throws std::invalid_argument naming the field: radius_m <= 0 or not finite,
  // min_time_gap_s < 0 or not finite.
  void validate() const;
};

struct LoopCandidate {
  std::uint64_t id = 0;
  double distance_m = 0.0;  // from the current loopframe's position
  bool stored = false;
};

class LoopCandidates {
 public:
  LoopCandidates();
  ~LoopCandidates();
  LoopCandidates(LoopCandidates&&) noexcept;
  LoopCandidates& operator=(LoopCandidates&&) noexcept;

  // Adds a loopframe. Live loopframes come in creation order: an index not greater than
  // the previous live one's, a duplicate id or a non-finite position is std::invalid_argument.
  // Stored loopframes may come in any order.
  void add(const Loopframe& loopframe);
  bool contains(std::uint64_t id) const;
  std::size_t size() const { return entries_.size(); }
  const Loopframe& get(std::uint64_t id) const;  // unknown id: std::invalid_argument
  // Moves a loopframe (after a pose-graph correction). Unknown id or non-finite position:
  // std::invalid_argument.
  void update_position(std::uint64_t id, const core::Vec3& position_world);
  // Several at once; all ids are checked before anything changes.
  void update_positions(const std::map<std::uint64_t, core::Vec3>& positions_world);

  // The loopframes within query.radius_m of current.position_world (inclusive), nearest
  // first (ties by id), excluding current.id itself and, among live loopframes only, those
  // with |index − current.index| <= skip_recent_count or |stamp − current.stamp| <
  // min_time_gap_s. `current` need not have been added.
  std::vector<LoopCandidate> query(const Loopframe& current, const CandidateQuery& query) const;
  // The same for an added loopframe, at its stored position.
  std::vector<LoopCandidate> query(std::uint64_t current_id, const CandidateQuery& query) const;

 private:
  struct Tree;
  void rebuild_if_needed() const;

  std::vector<Loopframe> entries_;
  std::map<std::uint64_t, std::size_t> slot_of_id_;
  bool have_live_ = false;
  std::uint64_t last_live_index_ = 0;
  mutable std::unique_ptr<Tree> tree_;  // null = stale
};

}  // namespace rmgs::loop
