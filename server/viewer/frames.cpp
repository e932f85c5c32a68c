#include "viewer/frames.hpp"

#include <cmath>
#include <cstring>

#include "core/error.hpp"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "frames.cpp writes the little-endian wire format by memcpy of host values"
#endif

namespace rmgs::viewer {
namespace {

constexpr std::uint8_t kFlagCurrent = 0x01, kFlagCamera = 0x02;

void put_f32(std::vector<std::uint8_t>& out, double v) {
  const float f = float(v);
  const auto* b = reinterpret_cast<const std::uint8_t*>(&f);
  out.insert(out.end(), b, b + 4);
}

void put_pose(std::vector<std::uint8_t>& out, const core::SE3& T) {
  const core::Vec3& t = T.translation();
  const Eigen::Quaterniond& q = T.rotation().quaternion();
  for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()})
    put_f32(out, v);
}

float get_f32(const std::uint8_t* at) {
  float f;
  std::memcpy(&f, at, 4);
  if (!std::isfinite(f)) throw core::InputError("trajectory frame: non-finite value");
  return f;
}

core::SE3 get_pose(const std::uint8_t* at) {
  const core::Vec3 t(get_f32(at), get_f32(at + 4), get_f32(at + 8));
  Eigen::Quaterniond q(get_f32(at + 24), get_f32(at + 12), get_f32(at + 16), get_f32(at + 20));
  if (q.norm() < 1e-6) throw core::InputError("trajectory frame: zero-norm quaternion");
  q.normalize();
  return core::SE3(core::SO3(q), t);
}

}  // namespace

std::vector<std::uint8_t> encode_trajectory(const Trajectory& t) {
  std::vector<std::uint8_t> out(8, 0);
  out[0] = kTrajectoryOpcode;
  out[1] = (t.current_pose ? kFlagCurrent : 0) | (t.camera ? kFlagCamera : 0);
  const auto k = std::uint32_t(t.keyframe_poses.size());
  std::memcpy(out.data() + 4, &k, 4);
  out.reserve(8 + 28 * (k + 1) + 16);
  for (const core::SE3& T : t.keyframe_poses)
    put_pose(out, T);
  if (t.current_pose) put_pose(out, *t.current_pose);
  if (t.camera)
    for (double v : {double(t.camera->width), double(t.camera->height), t.camera->fx, t.camera->fy})
      put_f32(out, v);
  return out;
}

Trajectory decode_trajectory(const std::uint8_t* data, std::size_t bytes) {
  if (bytes < 8)
    throw core::InputError("trajectory frame of " + std::to_string(bytes) +
                           " bytes is shorter than its 8-byte header");
  if (data[0] != kTrajectoryOpcode)
    throw core::InputError("trajectory frame: opcode " + std::to_string(data[0]) + ", expected 2");
  const std::uint8_t flags = data[1];
  if (flags & ~(kFlagCurrent | kFlagCamera))
    throw core::InputError("trajectory frame: unknown flag bits " + std::to_string(flags));
  std::uint32_t k;
  std::memcpy(&k, data + 4, 4);
  const std::uint64_t expected =
      8 + 28ull * k + ((flags & kFlagCurrent) ? 28 : 0) + ((flags & kFlagCamera) ? 16 : 0);
  if (bytes != expected)
    throw core::InputError("trajectory frame of " + std::to_string(bytes) + " bytes, expected " +
                           std::to_string(expected) + " for " + std::to_string(k) + " poses");
  Trajectory t;
  const std::uint8_t* p = data + 8;
  for (std::uint32_t i = 0; i < k; ++i, p += 28)
    t.keyframe_poses.push_back(get_pose(p));
  if (flags & kFlagCurrent) {
    t.current_pose = get_pose(p);
    p += 28;
  }
  if (flags & kFlagCamera)
    t.camera = CameraModel{int(get_f32(p)), int(get_f32(p + 4)), get_f32(p + 8), get_f32(p + 12)};
  return t;
}

std::vector<std::uint8_t> encode_status(const nlohmann::json& status) {
  const std::string text = status.dump();
  std::vector<std::uint8_t> out(1 + text.size());
  out[0] = kStatusOpcode;
  std::memcpy(out.data() + 1, text.data(), text.size());
  return out;
}

nlohmann::json decode_status(const std::uint8_t* data, std::size_t bytes) {
  if (bytes < 1 || data[0] != kStatusOpcode)
    throw core::InputError("status frame: opcode is not 3");
  try {
    return nlohmann::json::parse(data + 1, data + bytes);
  } catch (const nlohmann::json::exception& e) {
    throw core::InputError(std::string("status frame: not JSON: ") + e.what());
  }
}

}  // namespace rmgs::viewer
