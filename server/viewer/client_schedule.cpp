#include "viewer/client_schedule.hpp"

#include <algorithm>
#include <limits>
#include <vector>

#include "viewer/frames.hpp"

namespace rmgs::viewer {

void ClientSchedule::reset() {
  status_sent_ = trajectory_sent_ = 0;
  sweep_ = 1;
  sent_.clear();
}

bool ClientSchedule::pending(const storage::TileKey& key, const TileEntry& e) const {
  const auto it = sent_.find(key);
  const std::uint32_t sent = it == sent_.end() ? 0 : it->second.version;
  // A tombstone matters only to a client that holds the tile.
  if (e.count == 0 && sent == 0) return false;
  return e.version > sent;
}

std::size_t ClientSchedule::pending_tiles(const PublishedState& state) const {
  std::size_t n = 0;
  if (state.tiles)
    for (const auto& [key, e] : *state.tiles)
      n += pending(key, e);
  return n;
}

std::optional<PickedFrame> ClientSchedule::pick(const PublishedState& state,
                                                Clock::time_point now) {
  (void)now;
  if (state.status_generation > status_sent_) {
    status_sent_ = state.status_generation;
    nlohmann::json status = state.status;
    const LatencyStats l = latency();
    if (l.count > 0)
      status["tile_latency_ms"] = {
          {"count", l.count}, {"p50", l.p50_ms}, {"p95", l.p95_ms}, {"max", l.max_ms}};
    PickedFrame f;
    f.kind = PickedFrame::Kind::kStatus;
    f.frame = std::make_shared<const std::vector<std::uint8_t>>(encode_status(status));
    return f;
  }
  if (state.trajectory && state.trajectory_generation > trajectory_sent_) {
    trajectory_sent_ = state.trajectory_generation;
    PickedFrame f;
    f.kind = PickedFrame::Kind::kTrajectory;
    f.frame = state.trajectory;
    return f;
  }
  if (!state.tiles) return std::nullopt;
  const Eigen::Vector3f focus = state.focus.value_or(Eigen::Vector3f::Zero());
  const std::pair<const storage::TileKey, TileEntry>* best = nullptr;
  const std::pair<const storage::TileKey, TileEntry>* best_next_sweep = nullptr;
  float best_d = std::numeric_limits<float>::infinity(), best_next_d = best_d;
  for (const auto& kv : *state.tiles) {
    if (!pending(kv.first, kv.second)) continue;
    const float d = (kv.second.centre - focus).squaredNorm();
    const auto it = sent_.find(kv.first);
    const bool this_sweep = it != sent_.end() && it->second.sweep == sweep_;
    if (!this_sweep && d < best_d) {
      best_d = d;
      best = &kv;
    } else if (this_sweep && d < best_next_d) {
      best_next_d = d;
      best_next_sweep = &kv;
    }
  }
  if (!best && best_next_sweep) {  // every pending tile went once: the next sweep begins
    ++sweep_;
    best = best_next_sweep;
  }
  if (!best) return std::nullopt;
  Sent& s = sent_[best->first];
  s.sweep = sweep_;
  s.version = best->second.version;
  s.changed_at = best->second.changed_at;
  s.acked = false;
  ++tiles_sent_;
  PickedFrame f;
  f.kind = PickedFrame::Kind::kTile;
  f.frame = best->second.frame;
  f.key = best->first;
  f.version = best->second.version;
  return f;
}

void ClientSchedule::ack(const storage::TileKey& key, std::uint32_t version,
                         Clock::time_point now) {
  const auto it = sent_.find(key);
  if (it == sent_.end() || it->second.version != version || it->second.acked) return;
  it->second.acked = true;
  latencies_ms_.push_back(
      std::chrono::duration<double, std::milli>(now - it->second.changed_at).count());
  if (latencies_ms_.size() > kLatencyWindow) latencies_ms_.pop_front();
}

LatencyStats ClientSchedule::latency() const {
  LatencyStats l;
  l.count = latencies_ms_.size();
  if (l.count == 0) return l;
  std::vector<double> v(latencies_ms_.begin(), latencies_ms_.end());
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[std::min(v.size() - 1, std::size_t(q * v.size()))]; };
  l.p50_ms = at(0.5);
  l.p95_ms = at(0.95);
  l.max_ms = v.back();
  return l;
}

}  // namespace rmgs::viewer
