#include "storage/checkpoint_buffer.hpp"

#include <stdexcept>
#include <utility>

namespace rmgs::storage {

CheckpointBuffer::CheckpointBuffer(MapStore& store, std::string session_id,
                                   std::size_t every_segments)
    : store_(store), session_id_(std::move(session_id)), every_(every_segments) {
  if (every_ < 1) throw std::invalid_argument("CheckpointBuffer: every_segments must be >= 1");
}

void CheckpointBuffer::add_segment(SegmentRecord segment) {
  const std::uint64_t id = segment.id;
  segments_.insert_or_assign(id, std::move(segment));
}

void CheckpointBuffer::add_keyframe(map::Keyframe keyframe) {
  const std::uint64_t id = keyframe.id;
  keyframes_.insert_or_assign(id, std::move(keyframe));
}

void CheckpointBuffer::add_edge(PoseGraphEdge edge) {
  edges_.insert_or_assign({edge.from, edge.to, static_cast<int>(edge.kind)}, std::move(edge));
}

void CheckpointBuffer::set_report(std::string report_json) {
  report_ = std::move(report_json);
}

bool CheckpointBuffer::commit_if_due() {
  return segments_.size() >= every_ && flush();
}

bool CheckpointBuffer::flush() {
  if (empty()) return false;
  CheckpointData d;
  d.segments.reserve(segments_.size());
  for (const auto& [id, s] : segments_)
    d.segments.push_back(s);
  d.keyframes.reserve(keyframes_.size());
  for (const auto& [id, k] : keyframes_)
    d.keyframes.push_back(k);
  for (const auto& [key, e] : edges_)
    d.edges.push_back(e);
  d.report_json = report_;
  store_.checkpoint(session_id_, d);  // throws: everything stays pending
  segments_.clear();
  keyframes_.clear();
  edges_.clear();
  report_.reset();
  ++checkpoints_;
  return true;
}

}  // namespace rmgs::storage
