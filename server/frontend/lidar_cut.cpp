#include "frontend/lidar_cut.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace rmgs::frontend {

ScanSplit split_scan_at(const sensors::LidarScan& scan, core::TimeNs cut_time,
                        core::TimeNs lidar_time_offset_ns) {
  ScanSplit s;
  s.before.stamp = s.after.stamp = scan.stamp;
  s.before.frame_id = s.after.frame_id = scan.frame_id;
  // Points with offset ≤ limit are at or before the cut.
  const core::TimeNs limit = cut_time - lidar_time_offset_ns - scan.stamp;
  for (const auto& p : scan.points) {
    (static_cast<core::TimeNs>(p.offset_ns) <= limit ? s.before : s.after).points.push_back(p);
  }
  return s;
}

void LidarCutBuffer::push(const sensors::LidarScan& scan) {
  if (!scan.frame_id.empty()) frame_id_ = scan.frame_id;
  for (const auto& p : scan.points) {
    const core::TimeNs t = scan.stamp + static_cast<core::TimeNs>(p.offset_ns);
    points_.push_back({t, p});
    latest_ = std::max(latest_, t + offset_ns_);
  }
}

sensors::LidarScan LidarCutBuffer::cut(core::TimeNs cut_time) {
  const core::TimeNs limit = cut_time - offset_ns_;  // on the LiDAR clock
  sensors::LidarScan out;
  out.frame_id = frame_id_;
  out.stamp = limit;
  std::deque<TimedPoint> rest;
  core::TimeNs earliest = std::numeric_limits<core::TimeNs>::max();
  core::TimeNs latest = std::numeric_limits<core::TimeNs>::min();
  for (const auto& tp : points_) {
    if (tp.t_lidar <= limit) {
      earliest = std::min(earliest, tp.t_lidar);
      latest = std::max(latest, tp.t_lidar);
    }
  }
  if (earliest <= latest) {
    if (latest - earliest > static_cast<core::TimeNs>(std::numeric_limits<std::uint32_t>::max()))
      throw core::InputError("LidarCutBuffer::cut: the points up to the cut span " +
                             std::to_string(core::to_seconds(latest - earliest)) +
                             " s, more than a point offset can hold");
    out.stamp = earliest;
  }
  for (auto& tp : points_) {
    if (tp.t_lidar <= limit) {
      sensors::LidarPoint p = tp.p;
      p.offset_ns = static_cast<std::uint32_t>(tp.t_lidar - earliest);
      out.points.push_back(p);
    } else {
      rest.push_back(tp);
    }
  }
  points_.swap(rest);
  return out;
}

}  // namespace rmgs::frontend
