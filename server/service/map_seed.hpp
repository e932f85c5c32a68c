// What a session that extends a stored map starts from (DESIGN.md §6, multi-session): the
// stored segments with their Gaussians and keyframes, the ids to continue from, and where
// the new session's world frame sits in the stored map's.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/se3.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"
#include "mapping/map_actor.hpp"
#include "storage/map_store.hpp"

namespace rmgs::service {

struct SeedSegment {
  std::uint32_t id = 0;
  map::Gaussians gaussians;              // the stored map's world frame
  std::vector<map::Keyframe> keyframes;  // training and held-out ones, with images
  mapping::CameraIntrinsics intrinsics;  // of the keyframes' images
};

struct MapSeed {
  std::vector<SeedSegment> segments;  // stored order (segment ids increase)
  std::uint64_t next_segment_id = 0, next_keyframe_id = 0;
  // T_map_imu of the session's first frame: the session's trajectory and map are moved by
  // T_map_session = T_map_first_imu · T_session_first_imu⁻¹ (a rigid change of world
  // frame). Unset: the session's world frame is taken for the map's (the robot starts
  // where the stored map's first session started, e.g. at its dock).
  std::optional<core::SE3> T_map_first_imu;

  bool empty() const { return segments.empty(); }
  std::size_t gaussians() const;
  std::size_t keyframes() const;
};

// The seed of a stored map loaded with images (storage::MapStore::load_map). Segments whose
// keyframes come without intrinsics cannot be trained on: their keyframes are left out
// (the Gaussians stay). Throws core::InputError for a segment or keyframe id that does not
// fit the pipeline's 32-bit segment ids.
MapSeed map_seed_from_store(storage::StoredMap stored);

}  // namespace rmgs::service
