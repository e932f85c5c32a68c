// Per-stream stamp order check at ingest: IMU, LiDAR and camera streams may interleave
// freely, but each must not go back in time (a scan's start, an image's stamp).
#pragma once

#include "sensors/packet_error.hpp"
#include "sensors/types.hpp"

namespace rmgs::sensors {

class StreamOrderCheck {
 public:
  // Throws PacketError("<stream>: stamp went backwards") and keeps its state unchanged,
  // so the next good packet is still accepted. Equal stamps are rejected as duplicates
  // for LiDAR and camera, and accepted for IMU (some drivers repeat a stamp).
  void check(const SensorPacket& p);

 private:
  TimeNs last_imu_ = 0;
  TimeNs last_lidar_ = 0;
  TimeNs last_image_ = 0;
};

}  // namespace rmgs::sensors
