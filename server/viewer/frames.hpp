// The viewer's non-tile binary frames (web/PROTOCOL.md "0x02 trajectory", "0x03 status");
// tiles are storage/tile_codec.hpp. Little-endian.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "viewer/catalog.hpp"

namespace rmgs::viewer {

constexpr std::uint8_t kTrajectoryOpcode = 0x02;
constexpr std::uint8_t kStatusOpcode = 0x03;

struct Trajectory {
  std::vector<core::SE3> keyframe_poses;  // T_world_camera
  std::optional<core::SE3> current_pose;  // T_world_camera
  std::optional<CameraModel> camera;
};

// 8-byte header, 7 float32 (tx ty tz qx qy qz qw) per keyframe pose, the current pose
// (flag bit 0), the camera width, height, fx, fy (flag bit 1).
std::vector<std::uint8_t> encode_trajectory(const Trajectory& t);
// The inverse; throws core::InputError naming the problem (short frame, wrong opcode,
// unknown flags, a size that does not match K and the flags, non-finite values).
Trajectory decode_trajectory(const std::uint8_t* data, std::size_t bytes);

// Opcode byte then the JSON text (UTF-8).
std::vector<std::uint8_t> encode_status(const nlohmann::json& status);
// The inverse; throws core::InputError for a wrong opcode or text that is not JSON.
nlohmann::json decode_status(const std::uint8_t* data, std::size_t bytes);

}  // namespace rmgs::viewer
