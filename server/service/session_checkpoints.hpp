// How a gRPC session's map reaches the store while it runs: the Pipeline's segment observer
// that queues every new segment (its initial Gaussians, keyframes with images, intrinsics)
// in the session's CheckpointBuffer and commits every `checkpoint_every_segments`, and the
// per-segment metadata the final write needs (loopframes, intrinsics) so that re-writing a
// segment with its optimized Gaussians keeps them.
#pragma once

#include <vector>
#include "service/pipeline.hpp"
#include "service/session_registry.hpp"

#include "storage/map_store.hpp"

namespace rmgs::service {

// The observer of `s` (which must outlive the pipeline; it holds a raw pointer). A failed
// commit is logged and kept pending: the next checkpoint retries it.
SegmentObserver checkpoint_observer(Session& s);

// Records the metadata of a stored map's segments in `s` (a session extending it), so the
// final write keeps their loopframes and intrinsics.
void remember_stored_segments(Session& s, const std::vector<storage::SegmentInfo>& stored);

}  // namespace rmgs::service
