// Conversion between the wire messages (proto/rmgs/v1/sensor.proto) and the in-memory
// sensor types, with validation where data enters: every from_proto throws PacketError
// (or core::InputError for configs) naming what is wrong, and produces nothing partial.
#pragma once

#include <vector>

#include "rmgs/v1/sensor.pb.h"
#include "sensors/packet_error.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::sensors {

// Bytes of one point record on the wire; records may be longer (padding).
constexpr std::uint32_t kMinPointStride = 22;
constexpr std::uint32_t kDefaultPointStride = 24;
// More than any real LiDAR delivers in one scan; bounds what a bad packet can allocate.
constexpr std::uint32_t kMaxPointsPerScan = 2'000'000;
constexpr std::uint32_t kMaxImageSide = 16384;

// Samples in the batch's order; throws on a non-finite value, a stamp <= 0 (or within
// ~5 s of INT64_MAX, where the pipeline's stamp sums would overflow) or a stamp that
// goes back within the batch.
std::vector<ImuSample> from_proto(const v1::ImuBatch& batch);
// Throws on a stride < 22, a byte count that is not point_count * stride, a non-finite
// coordinate, or too many points.
LidarScan from_proto(const v1::LidarScan& scan);
// Throws on an unknown encoding, a size out of range, a raw buffer whose length does not
// match width*height*channels, or compressed bytes without a JPEG/PNG signature.
CameraImage from_proto(const v1::CameraImage& image);
// Throws core::InputError naming the field (intrinsics, quaternion norm, noise densities).
SensorConfig from_proto(const v1::SensorConfig& config);

v1::ImuBatch to_proto(const std::vector<ImuSample>& samples);
// Points are packed with kDefaultPointStride.
v1::LidarScan to_proto(const LidarScan& scan);
v1::CameraImage to_proto(const CameraImage& image);
v1::SensorConfig to_proto(const SensorConfig& config);

v1::Pose to_proto(const core::SE3& T);
// Throws core::InputError if the quaternion is not unit length (within 1e-3) or non-finite.
core::SE3 from_proto(const v1::Pose& pose, const char* field);

}  // namespace rmgs::sensors
