#include "mapping/window_sampler.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace rmgs::mapping {

void WindowSamplerConfig::check() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("WindowSamplerConfig: " + what);
  };
  if (recent_segments < 1 || recent_segments > 1000) fail("recent_segments must be in [1, 1000]");
  if (recent_views < 0 || recent_views > 64) fail("recent_views must be in [0, 64]");
  if (history_views < 0 || history_views > 64) fail("history_views must be in [0, 64]");
  if (recent_views + history_views < 1) fail("recent_views + history_views must be >= 1");
}

WindowSamplerConfig parse_window_sampler_config(const core::ConfigNode& s) {
  WindowSamplerConfig c;
  c.recent_segments = s.get_in_range<int>("recent_segments", c.recent_segments, 1, 1000);
  c.recent_views = s.get_in_range<int>("recent_views", c.recent_views, 0, 64);
  c.history_views = s.get_in_range<int>("history_views", c.history_views, 0, 64);
  if (c.recent_views + c.history_views < 1)
    s.fail("history_views", "recent_views + history_views must be at least 1");
  s.check_no_unknown_keys();
  return c;
}

std::vector<ViewCandidate> view_candidates(const std::vector<map::Keyframe>& keyframes) {
  std::vector<ViewCandidate> out;
  out.reserve(keyframes.size());
  for (const map::Keyframe& k : keyframes)
    out.push_back({k.id, k.segment_id, k.held_out});
  return out;
}

WindowSampler::WindowSampler(const WindowSamplerConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {
  config_.check();
}

std::uint64_t WindowSampler::draw_below(std::uint64_t n) {
  // Accept only draws below the largest multiple of n, so every residue is equally likely.
  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t limit = max - (max % n + 1) % n;  // count of accepted values - 1
  std::uint64_t r;
  do {
    r = rng_();
  } while (r > limit);
  return r % n;
}

void WindowSampler::draw_from(std::vector<std::uint64_t>& pool, int count,
                              std::vector<std::uint64_t>& out) {
  const std::size_t k = std::min(pool.size(), static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(draw_below(pool.size() - i));
    std::swap(pool[i], pool[j]);
    out.push_back(pool[i]);
  }
}

std::vector<std::uint64_t> WindowSampler::sample(const std::vector<ViewCandidate>& candidates) {
  // The recent window's segments: the highest distinct segment ids among trainable views.
  std::vector<std::uint64_t> segments;
  for (const ViewCandidate& c : candidates)
    if (!c.held_out) segments.push_back(c.segment_id);
  std::sort(segments.begin(), segments.end());
  segments.erase(std::unique(segments.begin(), segments.end()), segments.end());
  if (segments.empty()) return {};
  const std::size_t k =
      std::min(segments.size(), static_cast<std::size_t>(config_.recent_segments));
  const std::uint64_t first_recent = segments[segments.size() - k];

  // Pools sorted by keyframe id, so the draw does not depend on the caller's order.
  std::vector<std::uint64_t> recent, history;
  for (const ViewCandidate& c : candidates) {
    if (c.held_out) continue;
    (c.segment_id >= first_recent ? recent : history).push_back(c.keyframe_id);
  }
  std::sort(recent.begin(), recent.end());
  std::sort(history.begin(), history.end());
  std::vector<std::uint64_t> all(recent);
  all.insert(all.end(), history.begin(), history.end());
  std::sort(all.begin(), all.end());
  const auto dup = std::adjacent_find(all.begin(), all.end());
  if (dup != all.end())
    throw std::invalid_argument("WindowSampler: keyframe id " + std::to_string(*dup) +
                                " given twice");

  std::vector<std::uint64_t> out;
  draw_from(recent, config_.recent_views, out);
  draw_from(history, config_.history_views, out);
  return out;
}

std::vector<std::uint64_t> WindowSampler::sample_uniform(
    const std::vector<ViewCandidate>& candidates, int count) {
  std::vector<std::uint64_t> pool;
  for (const ViewCandidate& c : candidates)
    if (!c.held_out) pool.push_back(c.keyframe_id);
  std::sort(pool.begin(), pool.end());
  const auto dup = std::adjacent_find(pool.begin(), pool.end());
  if (dup != pool.end())
    throw std::invalid_argument("WindowSampler: keyframe id " + std::to_string(*dup) +
                                " given twice");
  std::vector<std::uint64_t> out;
  draw_from(pool, count, out);
  return out;
}

}  // namespace rmgs::mapping
