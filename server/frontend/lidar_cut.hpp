// Time sync as FAST-LIVO2: LiDAR points are cut at each camera timestamp, so the LiDAR and
// visual updates run at image times. Times are int64 ns; a point's time on the IMU clock is
// scan.stamp + offset_ns + lidar_time_offset_ns, and cut times are on the IMU clock.
// Returned scans stay on the LiDAR clock (stamp and offsets), like the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>

#include "core/time.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

struct ScanSplit {
  sensors::LidarScan before;  // points timed at or before the cut
  sensors::LidarScan after;   // points timed after the cut
};

// Splits `scan` at `cut_time` (IMU clock). Both parts keep the scan's stamp and frame_id,
// every point its offset, and the points their order.
ScanSplit split_scan_at(const sensors::LidarScan& scan, core::TimeNs cut_time,
                        core::TimeNs lidar_time_offset_ns = 0);

// Accumulates LiDAR points across scans and hands out everything up to each cut time: the
// remainder after a cut waits for the next one (FAST-LIVO2's lidar cut at camera times).
class LidarCutBuffer {
 public:
  explicit LidarCutBuffer(core::TimeNs lidar_time_offset_ns = 0)
      : offset_ns_(lidar_time_offset_ns) {}

  void push(const sensors::LidarScan& scan);

  // Removes and returns the buffered points timed at or before `cut_time` (IMU clock), in
  // arrival order, as one scan whose stamp is their earliest LiDAR-clock time (empty scan
  // with stamp cut_time - offset when there are none). Throws core::InputError if they span
  // more than an offset_ns can hold (~4.29 s).
  sensors::LidarScan cut(core::TimeNs cut_time);

  std::size_t size() const { return points_.size(); }
  // The latest point time pushed so far (IMU clock), or INT64_MIN with none: a cut at or
  // before it has all its points when scans arrive in order.
  core::TimeNs latest_time() const { return latest_; }

 private:
  struct TimedPoint {
    core::TimeNs t_lidar;  // absolute, LiDAR clock
    sensors::LidarPoint p;
  };
  core::TimeNs offset_ns_;
  std::deque<TimedPoint> points_;
  std::string frame_id_;
  core::TimeNs latest_ = INT64_MIN;
};

}  // namespace rmgs::frontend
