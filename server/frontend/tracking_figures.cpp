#include "frontend/tracking_figures.hpp"

#include <cstdio>

#include <algorithm>
#include <cmath>

namespace rmgs::frontend {

namespace {

// Bin layout: 1000 bins of 0.1 ms to 100 ms, 900 of 1 ms to 1 s, 9900 of 10 ms to 100 s,
// one overflow bin. A frame's period is ~100 ms, so the fine part covers what matters.
constexpr int kFine = 1000, kMid = 900, kCoarse = 9900;
constexpr int kBins = kFine + kMid + kCoarse + 1;

int bin_of(double ms) {
  if (ms < 100) return int(ms * 10);
  if (ms < 1000) return kFine + int(ms - 100);
  if (ms < 100000) return kFine + kMid + int((ms - 1000) / 10);
  return kBins - 1;
}

double upper_edge(int b) {
  if (b < kFine) return (b + 1) * 0.1;
  if (b < kFine + kMid) return 100 + (b - kFine + 1);
  if (b < kBins - 1) return 1000 + (b - kFine - kMid + 1) * 10.0;
  return 100000;
}

}  // namespace

TrackingRecorder::TrackingRecorder() : bins_(kBins, 0) {}

void TrackingRecorder::add_frame(core::TimeNs stamp, double latency_ms) {
  const double ms = std::isfinite(latency_ms) ? std::max(0.0, latency_ms) : 0.0;
  ++bins_[std::size_t(bin_of(ms))];
  ++f_.frames;
  sum_ms_ += ms;
  f_.last_ms = ms;
  f_.max_ms = std::max(f_.max_ms, ms);
  if (have_stamp_ && stamp > last_stamp_ && ms > double(stamp - last_stamp_) * 1e-6) ++f_.late;
  last_stamp_ = have_stamp_ ? std::max(last_stamp_, stamp) : stamp;
  have_stamp_ = true;
}

void TrackingRecorder::add_wait(double ms) {
  if (!(ms > kMinWaitMs)) return;
  f_.waited_ms += ms;
  ++f_.waits;
}

void TrackingRecorder::set_counts(std::uint64_t dropped, std::uint64_t resets) {
  f_.dropped = dropped;
  f_.resets = resets;
}

template <std::size_t N>
std::array<double, N> TrackingRecorder::percentiles(const std::array<double, N>& qs) const {
  std::array<double, N> out{};
  if (f_.frames == 0) return out;
  out.fill(f_.max_ms);
  // Nearest rank: the smallest value with at least q of the frames at or below it.
  std::size_t next = 0;
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins && next < N; ++b) {
    seen += bins_[std::size_t(b)];
    while (next < N && seen >= std::max<std::uint64_t>(
                                   1, std::uint64_t(std::ceil(qs[next] * double(f_.frames)))))
      out[next++] = std::min(upper_edge(b), f_.max_ms);
  }
  return out;
}

TrackingFigures TrackingRecorder::figures() const {
  TrackingFigures out = f_;
  const std::array<double, 3> p = percentiles<3>({0.50, 0.90, 0.99});
  out.p50_ms = p[0];
  out.p90_ms = p[1];
  out.p99_ms = p[2];
  out.mean_ms = f_.frames > 0 ? sum_ms_ / double(f_.frames) : 0.0;
  return out;
}

std::string format_tracking_line(const TrackingFigures& t) {
  char line[256];
  std::snprintf(line, sizeof line,
                "tracking: %llu poses, latency p50 %.1f / p90 %.1f / p99 %.1f / max %.1f ms, "
                "late %llu, dropped %llu, resets %llu",
                (unsigned long long)t.frames, t.p50_ms, t.p90_ms, t.p99_ms, t.max_ms,
                (unsigned long long)t.late, (unsigned long long)t.dropped,
                (unsigned long long)t.resets);
  return line;
}

}  // namespace rmgs::frontend
