#include "sensors/types.hpp"

#include <algorithm>

namespace rmgs::sensors {

TimeNs LidarScan::end_stamp() const {
  std::uint32_t last = 0;
  for (const auto& p : points)
    last = std::max(last, p.offset_ns);
  return stamp + static_cast<TimeNs>(last);
}

const char* to_string(ImageEncoding e) {
  switch (e) {
    case ImageEncoding::kJpeg:
      return "jpeg";
    case ImageEncoding::kPng:
      return "png";
    case ImageEncoding::kRgb8:
      return "rgb8";
    case ImageEncoding::kBgr8:
      return "bgr8";
    case ImageEncoding::kMono8:
      return "mono8";
  }
  return "?";
}

TimeNs packet_stamp(const SensorPacket& p) {
  return std::visit([](const auto& v) { return v.stamp; }, p);
}

std::size_t packet_bytes(const SensorPacket& p) {
  std::size_t payload = 0;
  if (const auto* scan = std::get_if<LidarScan>(&p))
    payload = scan->points.capacity() * sizeof(LidarPoint) + scan->frame_id.capacity();
  else if (const auto* image = std::get_if<CameraImage>(&p))
    payload = image->data.capacity();
  return sizeof(SensorPacket) + payload;
}

}  // namespace rmgs::sensors
