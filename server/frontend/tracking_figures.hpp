// How well tracking kept up (issue 19): per-frame front-end latency from the arrival of the
// data that completed a frame to its pose, frames late and dropped, and resets. The
// service's pipeline and rmgs-odometry record the same figures, so the front-end alone and
// inside the full pipeline compare one to one.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/time.hpp"

namespace rmgs::frontend {

struct TrackingFigures {
  std::uint64_t frames = 0;  // poses out
  // Latency percentiles (nearest rank) in milliseconds, to the histogram's resolution: 0.1 ms
  // below 100 ms, 1 ms below 1 s, 10 ms beyond (the upper edge of the bin is reported);
  // max_ms is exact. All 0 before the first frame.
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0, mean_ms = 0;
  double last_ms = 0;  // the latest frame's, exact
  // Frames whose latency exceeded their period (the stamp gap to the frame before): the
  // pose came out after the next frame's data could have been there. The first frame has
  // no period and is never late.
  std::uint64_t late = 0;
  // Camera images that never became a frame (before the IMU initialized, or older than the
  // state): the pipeline never skips a frame on purpose, so this is the front-end's own count.
  std::uint64_t dropped = 0;
  // Divergences reset to the last good state (EstimatorStatus::recoveries).
  std::uint64_t resets = 0;
  // Inside the pipeline: how long the front-end waited for the mapper to take its frames
  // (the bounded frame queue full), in total and how often. Tracking that waits on mapping
  // shows here; rmgs-odometry has no mapper and leaves them 0.
  double waited_ms = 0;
  std::uint64_t waits = 0;
};

// The "tracking: …" summary line rmgs-odometry and `rmgs run` print (no newline; bench
// scripts parse it): poses, latency p50/p90/p99/max, late, dropped, resets.
std::string format_tracking_line(const TrackingFigures& t);

// Accumulates latencies in a fixed histogram, so memory stays bounded over any session
// length. Not thread-safe: one recording thread; copy figures() out under the caller's lock.
class TrackingRecorder {
 public:
  TrackingRecorder();
  // One frame's pose out at `latency_ms` (>= 0; negative is clamped to 0) after its data
  // arrived; `stamp` (sensor time) gives its period against the previous frame's.
  void add_frame(core::TimeNs stamp, double latency_ms);
  // The front-end waited `ms` to hand a frame on (counted when over 1 ms: a queue push that
  // did not wait takes microseconds).
  void add_wait(double ms);
  // The front-end's own counts, copied from its status (monotone; the latest wins).
  void set_counts(std::uint64_t dropped, std::uint64_t resets);
  TrackingFigures figures() const;

 public:
  // A push that found the frame queue full but waited less than this is not counted.
  static constexpr double kMinWaitMs = 1.0;

 private:
  // The nearest-rank percentiles for each q of `qs` (ascending), in one pass over the bins.
  template <std::size_t N>
  std::array<double, N> percentiles(const std::array<double, N>& qs) const;

  std::vector<std::uint32_t> bins_;
  TrackingFigures f_;
  double sum_ms_ = 0;
  core::TimeNs last_stamp_ = 0;
  bool have_stamp_ = false;
};

}  // namespace rmgs::frontend
