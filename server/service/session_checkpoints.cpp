#include "service/session_checkpoints.hpp"

#include <mutex>

#include "core/log.hpp"

namespace rmgs::service {

SegmentObserver checkpoint_observer(Session& s) {
  Session* raw = &s;
  return [raw](const map::Gaussians& g, std::uint32_t id, const std::vector<map::Keyframe>& kfs,
               const mapping::CameraIntrinsics& in) {
    std::lock_guard<std::mutex> lock(raw->checkpoint_mutex);
    storage::SegmentRecord rec;
    rec.id = id;
    rec.gaussians = g;
    for (const map::Keyframe& k : kfs) {
      if (k.is_loopframe && !rec.opened_by) rec.opened_by = k.id;
      raw->checkpoints->add_keyframe(k);
    }
    rec.intrinsics = storage::Pinhole{in.fx, in.fy, in.cx, in.cy};
    storage::SegmentRecord meta;
    meta.opened_by = rec.opened_by;
    meta.intrinsics = rec.intrinsics;
    raw->segment_meta[id] = std::move(meta);
    raw->checkpoints->add_segment(std::move(rec));
    try {
      raw->checkpoints->commit_if_due();
    } catch (const std::exception& e) {  // kept pending; the next checkpoint retries
      spdlog::warn("session {}: checkpoint failed: {}", raw->id, e.what());
    }
  };
}

void remember_stored_segments(Session& s, const std::vector<storage::SegmentInfo>& stored) {
  std::lock_guard<std::mutex> lock(s.checkpoint_mutex);
  for (const storage::SegmentInfo& info : stored) {
    storage::SegmentRecord meta;
    meta.opened_by = info.opened_by;
    meta.closed_by = info.closed_by;
    meta.intrinsics = info.intrinsics;
    s.segment_meta[std::uint32_t(info.id)] = std::move(meta);
  }
}

}  // namespace rmgs::service
