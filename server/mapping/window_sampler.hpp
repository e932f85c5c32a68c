// Training-view selection over two windows (PAPER.md, Sec. III-C): a "recent" window, the
// keyframes of the latest `recent_segments` segments, and a "history" window, all older
// keyframes. Each call draws up to `recent_views` distinct views from the recent window and
// up to `history_views` from the history window; a window with fewer candidates gives all
// of them, and its shortfall is not moved to the other window (so the balance between fast
// adaptation and long-range consistency is the configured one, never silently changed).
// Held-out keyframes are never candidates.
//
// Deterministic: the same seed and the same sequence of calls give the same ids on every
// platform (std::mt19937_64's output is fixed by the standard; the bounded draw is our own,
// because std::uniform_int_distribution differs between standard libraries).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "core/config_node.hpp"
#include "map/keyframe.hpp"

namespace rmgs::mapping {

struct WindowSamplerConfig {
  // Chosen: as many recent segments as the optimizer keeps trainable (the paper's K is
  // not given); 2 = the newest segment and the one it overlaps with.
  int recent_segments = 2;
  // Chosen: 2 recent + 1 history views per iteration, weighted to the new Gaussians.
  int recent_views = 2;
  int history_views = 1;

  // Throws std::invalid_argument when a value is out of the ranges parse accepts.
  void check() const;
};

// Reads recent_segments [1, 1000], recent_views [0, 64] and history_views [0, 64] from
// `section` (absent keys keep the defaults; recent_views + history_views must be >= 1).
// An unknown key or out-of-range value is a core::ConfigError naming it.
WindowSamplerConfig parse_window_sampler_config(const core::ConfigNode& section);

// What the sampler needs of a keyframe.
struct ViewCandidate {
  std::uint64_t keyframe_id = 0;
  std::uint64_t segment_id = 0;
  bool held_out = false;
};

std::vector<ViewCandidate> view_candidates(const std::vector<map::Keyframe>& keyframes);

class WindowSampler {
 public:
  // Throws std::invalid_argument for an invalid config.
  WindowSampler(const WindowSamplerConfig& config, std::uint64_t seed);

  // Pass only committed keyframes (those whose segment's Gaussians are in the map): the
  // recent window is the `recent_segments` highest segment ids among the non-held-out
  // candidates. Returns keyframe ids, the recent draws first, then the history draws; no
  // id twice. Empty when there is no trainable candidate. Throws std::invalid_argument
  // when a trainable keyframe id appears twice.
  std::vector<std::uint64_t> sample(const std::vector<ViewCandidate>& candidates);
  std::vector<std::uint64_t> sample(const std::vector<map::Keyframe>& keyframes) {
    return sample(view_candidates(keyframes));
  }

  // Up to `count` distinct trainable ids drawn uniformly over every candidate (no windows),
  // e.g. for an end-of-stream refinement; same determinism and errors as sample().
  std::vector<std::uint64_t> sample_uniform(const std::vector<ViewCandidate>& candidates,
                                            int count);

  const WindowSamplerConfig& config() const { return config_; }

 private:
  // Uniform in [0, n), n >= 1, by rejection (no modulo bias).
  std::uint64_t draw_below(std::uint64_t n);
  // Appends up to `count` distinct entries of `pool` (partial Fisher-Yates; reorders pool).
  void draw_from(std::vector<std::uint64_t>& pool, int count, std::vector<std::uint64_t>& out);

  WindowSamplerConfig config_;
  std::mt19937_64 rng_;
};

}  // namespace rmgs::mapping
