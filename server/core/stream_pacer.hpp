// Feeding a recording at a multiple of its recorded rate: the packet at stream time s (from
// the first packet's stamp) is due at wall time start + s / rate. Used by every tool with a
// `--rate` (rmgs run / rmgs-map, rmgs-odometry, rmgs-upload), so they pace alike.
#pragma once

#include <algorithm>
#include <chrono>
#include <thread>

#include "core/time.hpp"

namespace rmgs::core {

class StreamPacer {
 public:
  using Clock = std::chrono::steady_clock;
  // rate ≤ 0: as fast as possible (never waits). The clock starts at the first packet.
  explicit StreamPacer(double rate) : rate_(rate) {}

  // The wall time packet `stamp` is due (the newest stamp so far counts, so a packet older
  // than one before it is due at once).
  Clock::time_point due(TimeNs stamp) {
    if (!started_) {
      started_ = true;
      first_ = newest_ = stamp;
      start_ = Clock::now();
    }
    newest_ = std::max(newest_, stamp);
    if (!(rate_ > 0)) return start_;
    return start_ + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(double(newest_ - first_) * 1e-9 / rate_));
  }
  // Sleeps until `stamp` is due (returns at once when rate ≤ 0).
  void wait(TimeNs stamp) {
    const Clock::time_point t = due(stamp);
    if (rate_ > 0) std::this_thread::sleep_until(t);
  }
  bool paced() const { return rate_ > 0; }

 private:
  double rate_;
  bool started_ = false;
  TimeNs first_ = 0, newest_ = 0;
  Clock::time_point start_;
};

}  // namespace rmgs::core
