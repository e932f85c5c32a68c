// The pipeline's watch over tracking (issue 19): the front-end thread reports every pose it
// puts out with its latency; the monitor keeps the tracking figures and the shed level that
// mapping must work at. Thread-safe: the front-end writes, status readers copy.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>

#include "frontend/tracking_figures.hpp"
#include "service/mapping_shedding.hpp"

namespace rmgs::service {

class TrackingMonitor {
 public:
  explicit TrackingMonitor(const TrackingFirstConfig& config) : policy_(config) {}

  // A pose out `latency_ms` after its data arrived (front-end thread); `paced`: the stream
  // arrives live (MappingShedPolicy::observe). Returns the shed level mapping should work
  // at from now on (also readable as level()).
  int frame_out(core::TimeNs stamp, double latency_ms, bool paced = true) {
    std::lock_guard<std::mutex> lock(mutex_);
    recorder_.add_frame(stamp, latency_ms);
    level_ = policy_.observe(latency_ms, paced);
    return level_;
  }
  // The front-end waited `ms` for the mapper to take a frame.
  void frame_wait(double ms) {
    if (!(ms > frontend::TrackingRecorder::kMinWaitMs)) return;  // not a wait: no lock
    std::lock_guard<std::mutex> lock(mutex_);
    recorder_.add_wait(ms);
  }
  // The front-end's own counts (images dropped, resets), monotone.
  void set_counts(std::uint64_t dropped, std::uint64_t resets) {
    std::lock_guard<std::mutex> lock(mutex_);
    recorder_.set_counts(dropped, resets);
  }
  int level() const { return level_; }  // any thread, lock-free (the mapper reads it per frame)
  frontend::TrackingFigures tracking() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return recorder_.figures();
  }
  SheddingFigures shedding() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return policy_.figures();
  }

 private:
  mutable std::mutex mutex_;
  frontend::TrackingRecorder recorder_;
  MappingShedPolicy policy_;
  std::atomic<int> level_{0};
};

}  // namespace rmgs::service
