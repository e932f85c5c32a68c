#include "service/mapping_shedding.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rmgs::service {

void TrackingFirstConfig::check() const {
  if (mapping_nice < 0 || mapping_nice > 19 || mapper_nice < 0 || mapper_nice > 19)
    throw std::invalid_argument("tracking: mapping_nice and mapper_nice must be in [0, 19]");
  if (mapping_threads < 0 || mapping_threads > 1024)
    throw std::invalid_argument("tracking: mapping_threads must be in [0, 1024]");
  if (!(shed_above_ms > 0) || !std::isfinite(shed_above_ms))
    throw std::invalid_argument("tracking: shed_above_ms must be positive");
  if (!(calm_below_ms > 0) || !(calm_below_ms < shed_above_ms))
    throw std::invalid_argument("tracking: calm_below_ms must be in (0, shed_above_ms)");
  if (calm_frames < 1) throw std::invalid_argument("tracking: calm_frames must be at least 1");
  if (max_level < 0) throw std::invalid_argument("tracking: max_level must not be negative");
}

TrackingFirstConfig parse_tracking_first_config(const core::ConfigNode& s) {
  TrackingFirstConfig c;
  c.mapping_nice = s.get_in_range<int>("mapping_nice", c.mapping_nice, 0, 19);
  c.mapper_nice = s.get_in_range<int>("mapper_nice", c.mapper_nice, 0, 19);
  c.mapping_threads = s.get_in_range<int>("mapping_threads", c.mapping_threads, 0, 1024);
  c.shed = s.get_or<bool>("shed", c.shed);
  c.shed_above_ms = s.get_in_range<double>("shed_above_ms", c.shed_above_ms, 1e-3, 1e4);
  c.calm_below_ms = s.get_in_range<double>("calm_below_ms", c.calm_below_ms, 1e-3, 1e4);
  c.calm_frames = s.get_in_range<int>("calm_frames", c.calm_frames, 1, 100000);
  c.max_level = s.get_in_range<int>("max_level", c.max_level, 0, 100);
  s.check_no_unknown_keys();
  if (!(c.calm_below_ms < c.shed_above_ms))
    s.fail("calm_below_ms",
           "must be below shed_above_ms (" + core::format_number(c.shed_above_ms) + ")");
  return c;
}

bool live_paced(double stream_s, double wall_s) {
  return stream_s <= 1.25 * wall_s + 1.0;
}

MappingShedPolicy::MappingShedPolicy(const TrackingFirstConfig& config) : config_(config) {
  config_.check();
}

int MappingShedPolicy::observe(double latency_ms, bool paced) {
  if (config_.shed && paced) {
    step(latency_ms);
  } else {
    f_.level = 0;
    calm_ = 0;
  }
  f_.max_level_reached = std::max(f_.max_level_reached, f_.level);
  if (f_.level > 0) ++f_.frames_shedding;
  return f_.level;
}

void MappingShedPolicy::step(double latency_ms) {
  if (latency_ms > config_.shed_above_ms) {
    calm_ = 0;
    if (f_.level < config_.max_level) {
      ++f_.level;
      ++f_.raises;
    }
  } else if (latency_ms < config_.calm_below_ms) {
    if (f_.level > 0 && ++calm_ >= config_.calm_frames) {
      --f_.level;
      calm_ = 0;
    }
  } else {
    calm_ = 0;  // held up a little: not calm, not yet slow
  }
}

}  // namespace rmgs::service
