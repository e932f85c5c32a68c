// Time is int64 nanoseconds since the Unix epoch everywhere (DESIGN.md §4).
#pragma once

#include <cmath>
#include <cstdint>

namespace rmgs::core {

using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSecond = 1'000'000'000;

constexpr double to_seconds(TimeNs t) {
  return static_cast<double>(t) * 1e-9;
}

// Rounds to the nearest nanosecond.
inline TimeNs from_seconds(double s) {
  return static_cast<TimeNs>(std::llround(s * 1e9));
}

}  // namespace rmgs::core
