#include "sensors/stream_order.hpp"

#include <string>

namespace rmgs::sensors {
namespace {

void advance(TimeNs& last, TimeNs stamp, const char* stream, bool allow_equal) {
  const bool ok = allow_equal ? stamp >= last : stamp > last;
  if (!ok) {
    const bool dup = stamp == last;
    throw PacketError(std::string(stream) + (dup ? ": duplicate stamp" : ": stamp went backwards"),
                      "stamp " + std::to_string(stamp) + " after " + std::to_string(last));
  }
  last = stamp;
}

}  // namespace

void StreamOrderCheck::check(const SensorPacket& p) {
  if (const auto* s = std::get_if<ImuSample>(&p))
    advance(last_imu_, s->stamp, "imu", true);
  else if (const auto* l = std::get_if<LidarScan>(&p))
    advance(last_lidar_, l->stamp, "lidar", false);
  else
    advance(last_image_, std::get<CameraImage>(p).stamp, "image", false);
}

}  // namespace rmgs::sensors
