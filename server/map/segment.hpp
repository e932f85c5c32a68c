// A segment: the training keyframes from one loopframe up to (not including) the next
// (PAPER.md, Sec. III-B: successive loopframes cut the keyframes into segments). The
// loopframe that closes a segment is the first keyframe of the next one, so the segments
// of a stream partition its training keyframes; the closing loopframe is recorded here
// because the cascaded initialization pairs the opening and closing loopframe images.
// Container only (DESIGN.md §3); the world points of a segment are aggregated by the caller.
//
// Invariants (check_consistent() throws std::invalid_argument naming the broken one):
//   - keyframe_ids is non-empty, strictly increasing, and front() == opened_by;
//   - closed_by, when set, is greater than every id in keyframe_ids (it is not one of them);
//   - held_out_keyframe_ids is strictly increasing and disjoint from keyframe_ids.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rmgs::map {

struct Segment {
  std::uint64_t id = 0;  // 0, 1, 2, ... in the order segments open
  // Training keyframes, in order; the first is the opening loopframe.
  std::vector<std::uint64_t> keyframe_ids;
  // Evaluation (held-out) keyframes taken while this segment was open: never trained on,
  // listed so a pose correction of the segment can move them too.
  std::vector<std::uint64_t> held_out_keyframe_ids;
  std::uint64_t opened_by = 0;             // the loopframe that opened it
  std::optional<std::uint64_t> closed_by;  // the loopframe that closed it; none when the
                                           // stream ended first (or it is still open)

  void check_consistent() const {
    const auto fail = [&](const std::string& what) {
      throw std::invalid_argument("Segment " + std::to_string(id) + ": " + what);
    };
    if (keyframe_ids.empty()) fail("has no keyframes");
    if (keyframe_ids.front() != opened_by) fail("the first keyframe is not the opening loopframe");
    for (std::size_t i = 1; i < keyframe_ids.size(); ++i)
      if (keyframe_ids[i] <= keyframe_ids[i - 1]) fail("keyframe ids are not strictly increasing");
    if (closed_by && *closed_by <= keyframe_ids.back())
      fail("the closing loopframe must come after every keyframe of the segment");
    for (std::size_t i = 1; i < held_out_keyframe_ids.size(); ++i)
      if (held_out_keyframe_ids[i] <= held_out_keyframe_ids[i - 1])
        fail("held-out keyframe ids are not strictly increasing");
    for (const std::uint64_t h : held_out_keyframe_ids)
      if (std::binary_search(keyframe_ids.begin(), keyframe_ids.end(), h))
        fail("keyframe " + std::to_string(h) + " is both held out and trained on");
  }
};

}  // namespace rmgs::map
