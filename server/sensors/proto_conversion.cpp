#include "sensors/proto_conversion.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace rmgs::sensors {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the wire point layout is little-endian; add byte swapping for this target");

// A rig's clock offsets are at most this, either way.
constexpr TimeNs kMaxTimeOffset = 1'000'000'000;
// The latest stamp a packet may carry: the pipeline adds a point's offset (uint32 ns) and a
// rig's time offset to stamps, and those sums must not overflow int64. Any stamp before the
// year 2262 is still accepted.
constexpr TimeNs kMaxStamp =
    std::numeric_limits<TimeNs>::max() - std::numeric_limits<std::uint32_t>::max() - kMaxTimeOffset;

bool stamp_ok(std::int64_t t) {
  return t > 0 && t <= kMaxStamp;
}

bool finite3(double x, double y, double z) {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
}

Eigen::Vector3d vec(const v1::Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

void set_vec(v1::Vec3* out, const Eigen::Vector3d& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

AccelUnit unit_from_proto(v1::AccelUnit u) {
  switch (u) {
    case v1::ACCEL_UNIT_G:
      return AccelUnit::kG;
    case v1::ACCEL_UNIT_MPS2:
      return AccelUnit::kMetersPerSecond2;
    default:
      return AccelUnit::kUnknown;
  }
}

v1::AccelUnit unit_to_proto(AccelUnit u) {
  switch (u) {
    case AccelUnit::kG:
      return v1::ACCEL_UNIT_G;
    case AccelUnit::kMetersPerSecond2:
      return v1::ACCEL_UNIT_MPS2;
    case AccelUnit::kUnknown:
      break;
  }
  return v1::ACCEL_UNIT_UNSPECIFIED;
}

std::size_t channels(ImageEncoding e) {
  switch (e) {
    case ImageEncoding::kRgb8:
    case ImageEncoding::kBgr8:
      return 3;
    case ImageEncoding::kMono8:
      return 1;
    default:
      return 0;  // compressed
  }
}

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw core::InputError(std::string("sensor config: ") + field + ": " + what);
}

// The densities reach the filter as its process noise: white noise must be positive (zero
// would claim a perfect IMU), bias random walks may be zero. rate_hz 0 (unset) is 200 Hz.
ImuNoise imu_noise_from_proto(const v1::ImuNoise& n) {
  for (double v : {n.gyro_noise_density(), n.accel_noise_density()})
    require(std::isfinite(v) && v > 0, "imu_noise", "noise densities must be finite and > 0");
  for (double v : {n.gyro_bias_random_walk(), n.accel_bias_random_walk()})
    require(std::isfinite(v) && v >= 0, "imu_noise", "bias random walks must be finite and >= 0");
  require(std::isfinite(n.rate_hz()) && n.rate_hz() >= 0 && n.rate_hz() <= 10000,
          "imu_noise.rate_hz", "out of range [0, 10000]");
  return {n.gyro_noise_density(), n.accel_noise_density(), n.gyro_bias_random_walk(),
          n.accel_bias_random_walk(), n.rate_hz() > 0 ? n.rate_hz() : ImuNoise{}.rate_hz};
}

}  // namespace

std::vector<ImuSample> from_proto(const v1::ImuBatch& batch) {
  std::vector<ImuSample> out;
  out.reserve(batch.samples_size());
  const AccelUnit unit = unit_from_proto(batch.accel_unit());
  TimeNs last = 0;
  for (int i = 0; i < batch.samples_size(); ++i) {
    const auto& s = batch.samples(i);
    const std::string at = "sample " + std::to_string(i);
    if (!stamp_ok(s.stamp_ns()))
      throw PacketError("imu: bad stamp", at + " has stamp " + std::to_string(s.stamp_ns()));
    if (s.stamp_ns() < last)
      throw PacketError("imu: stamp went backwards", at + " is older than the one before it");
    const auto& w = s.angular_velocity();
    const auto& a = s.linear_acceleration();
    if (!finite3(w.x(), w.y(), w.z()) || !finite3(a.x(), a.y(), a.z()))
      throw PacketError("imu: non-finite value", at + " has NaN or infinity");
    last = s.stamp_ns();
    ImuSample m;
    m.stamp = s.stamp_ns();
    m.gyro = vec(w);
    m.accel = vec(a);
    m.unit = unit;
    out.push_back(m);
  }
  return out;
}

LidarScan from_proto(const v1::LidarScan& scan) {
  if (!stamp_ok(scan.stamp_ns()))
    throw PacketError("lidar: bad stamp", "stamp " + std::to_string(scan.stamp_ns()));
  const std::uint32_t n = scan.point_count();
  const std::uint32_t stride = scan.point_stride();
  if (stride < kMinPointStride)
    throw PacketError("lidar: bad stride",
                      "stride " + std::to_string(stride) + " < " + std::to_string(kMinPointStride));
  if (n > kMaxPointsPerScan)
    throw PacketError("lidar: too many points",
                      std::to_string(n) + " > " + std::to_string(kMaxPointsPerScan));
  const std::string& bytes = scan.points();
  if (bytes.size() != static_cast<std::size_t>(n) * stride)
    throw PacketError("lidar: size mismatch", std::to_string(bytes.size()) + " bytes for " +
                                                  std::to_string(n) + " points of stride " +
                                                  std::to_string(stride));
  LidarScan out;
  out.stamp = scan.stamp_ns();
  out.frame_id = scan.frame_id();
  out.points.resize(n);
  const char* p = bytes.data();
  for (std::uint32_t i = 0; i < n; ++i, p += stride) {
    LidarPoint& q = out.points[i];
    std::memcpy(&q.x, p + 0, 4);
    std::memcpy(&q.y, p + 4, 4);
    std::memcpy(&q.z, p + 8, 4);
    std::memcpy(&q.intensity, p + 12, 4);
    std::memcpy(&q.offset_ns, p + 16, 4);
    q.ring = static_cast<std::uint8_t>(p[20]);
    q.tag = static_cast<std::uint8_t>(p[21]);
    if (!finite3(q.x, q.y, q.z) || !std::isfinite(q.intensity))
      throw PacketError("lidar: non-finite point",
                        "point " + std::to_string(i) + " has NaN or infinity");
  }
  return out;
}

CameraImage from_proto(const v1::CameraImage& image) {
  CameraImage out;
  if (!stamp_ok(image.stamp_ns()))
    throw PacketError("image: bad stamp", "stamp " + std::to_string(image.stamp_ns()));
  switch (image.encoding()) {
    case v1::IMAGE_ENCODING_JPEG:
      out.encoding = ImageEncoding::kJpeg;
      break;
    case v1::IMAGE_ENCODING_PNG:
      out.encoding = ImageEncoding::kPng;
      break;
    case v1::IMAGE_ENCODING_RGB8:
      out.encoding = ImageEncoding::kRgb8;
      break;
    case v1::IMAGE_ENCODING_BGR8:
      out.encoding = ImageEncoding::kBgr8;
      break;
    case v1::IMAGE_ENCODING_MONO8:
      out.encoding = ImageEncoding::kMono8;
      break;
    default:
      throw PacketError("image: unknown encoding", "encoding " + std::to_string(image.encoding()));
  }
  if (image.width() == 0 || image.height() == 0 || image.width() > kMaxImageSide ||
      image.height() > kMaxImageSide)
    throw PacketError("image: bad size",
                      std::to_string(image.width()) + "x" + std::to_string(image.height()));
  const std::string& d = image.data();
  const std::size_t ch = channels(out.encoding);
  if (ch > 0) {
    const std::size_t want = std::size_t{image.width()} * image.height() * ch;
    if (d.size() != want)
      throw PacketError("image: size mismatch",
                        std::to_string(d.size()) + " bytes, expected " + std::to_string(want));
  } else {
    const auto* u = reinterpret_cast<const unsigned char*>(d.data());
    const bool jpeg = d.size() > 3 && u[0] == 0xFF && u[1] == 0xD8;
    const bool png = d.size() > 8 && std::memcmp(d.data(), "\x89PNG\r\n\x1a\n", 8) == 0;
    if ((out.encoding == ImageEncoding::kJpeg && !jpeg) ||
        (out.encoding == ImageEncoding::kPng && !png))
      throw PacketError("image: bad signature",
                        std::string("data is not ") + to_string(out.encoding));
  }
  out.stamp = image.stamp_ns();
  out.width = image.width();
  out.height = image.height();
  out.held_out = image.held_out();
  out.data.assign(d.begin(), d.end());
  return out;
}

v1::Pose to_proto(const core::SE3& T) {
  v1::Pose p;
  set_vec(p.mutable_translation(), T.translation());
  const auto q = T.rotation().wxyz();
  p.mutable_rotation()->set_w(q[0]);
  p.mutable_rotation()->set_x(q[1]);
  p.mutable_rotation()->set_y(q[2]);
  p.mutable_rotation()->set_z(q[3]);
  return p;
}

core::SE3 from_proto(const v1::Pose& pose, const char* field) {
  const auto& q = pose.rotation();
  const auto& t = pose.translation();
  require(finite3(t.x(), t.y(), t.z()) && finite3(q.x(), q.y(), q.z()) && std::isfinite(q.w()),
          field, "non-finite value");
  const double norm = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  require(std::abs(norm - 1.0) <= 1e-3, field,
          "quaternion norm " + std::to_string(norm) + " is not 1");
  return core::SE3(core::SO3::from_wxyz(q.w(), q.x(), q.y(), q.z()), vec(t));
}

SensorConfig from_proto(const v1::SensorConfig& in) {
  SensorConfig c;
  c.name = in.name();
  c.has_camera = in.camera_enabled();
  if (c.has_camera) {
    const auto& k = in.camera();
    require(k.model().empty() || k.model() == "pinhole", "camera.model",
            "'" + k.model() + "' is not pinhole");
    require(k.width() > 0 && k.height() > 0 && k.width() <= kMaxImageSide &&
                k.height() <= kMaxImageSide,
            "camera.width/height", "out of range");
    require(std::isfinite(k.fx()) && std::isfinite(k.fy()) && k.fx() > 0 && k.fy() > 0,
            "camera.fx/fy", "must be positive");
    require(std::isfinite(k.cx()) && std::isfinite(k.cy()), "camera.cx/cy", "non-finite");
    require(k.distortion_size() <= 5, "camera.distortion", "at most 5 values (k1 k2 p1 p2 k3)");
    c.camera = {k.width(), k.height(), k.fx(), k.fy(), k.cx(), k.cy(), {}};
    for (int i = 0; i < k.distortion_size(); ++i) {
      require(std::isfinite(k.distortion(i)), "camera.distortion", "non-finite");
      c.camera.distortion[i] = k.distortion(i);
    }
    c.T_imu_camera = from_proto(in.t_imu_camera(), "T_imu_camera");
  }
  c.T_imu_lidar = from_proto(in.t_imu_lidar(), "T_imu_lidar");
  if (in.has_imu_noise()) c.imu_noise = imu_noise_from_proto(in.imu_noise());
  c.accel_unit = unit_from_proto(in.accel_unit());
  // Compared both ways, not through std::abs: abs(INT64_MIN) overflows (to INT64_MIN, which
  // passed as "within 1 s").
  const auto offset_ok = [](std::int64_t t) { return t >= -kMaxTimeOffset && t <= kMaxTimeOffset; };
  require(offset_ok(in.lidar_time_offset_ns()) && offset_ok(in.camera_time_offset_ns()),
          "time offsets", "more than 1 s");
  c.lidar_time_offset_ns = in.lidar_time_offset_ns();
  c.camera_time_offset_ns = in.camera_time_offset_ns();
  require(std::isfinite(in.lidar_blind_range_m()) && in.lidar_blind_range_m() >= 0 &&
              in.lidar_blind_range_m() <= 100,
          "lidar_blind_range_m", "out of range [0, 100]");
  c.lidar_blind_range_m = in.lidar_blind_range_m();
  require(in.camera_rolling_shutter_readout_ns() >= 0 &&
              in.camera_rolling_shutter_readout_ns() <= core::kNsPerSecond,
          "camera_rolling_shutter_readout_ns", "out of range [0, 1 s]");
  c.camera_rolling_shutter_readout_ns = in.camera_rolling_shutter_readout_ns();
  return c;
}

v1::ImuBatch to_proto(const std::vector<ImuSample>& samples) {
  v1::ImuBatch b;
  if (!samples.empty()) b.set_accel_unit(unit_to_proto(samples.front().unit));
  for (const auto& s : samples) {
    auto* m = b.add_samples();
    m->set_stamp_ns(s.stamp);
    set_vec(m->mutable_angular_velocity(), s.gyro);
    set_vec(m->mutable_linear_acceleration(), s.accel);
  }
  return b;
}

v1::LidarScan to_proto(const LidarScan& scan) {
  v1::LidarScan out;
  out.set_stamp_ns(scan.stamp);
  out.set_frame_id(scan.frame_id);
  out.set_point_count(static_cast<std::uint32_t>(scan.points.size()));
  out.set_point_stride(kDefaultPointStride);
  std::string bytes(scan.points.size() * kDefaultPointStride, '\0');
  char* p = bytes.data();
  for (const auto& q : scan.points) {
    std::memcpy(p + 0, &q.x, 4);
    std::memcpy(p + 4, &q.y, 4);
    std::memcpy(p + 8, &q.z, 4);
    std::memcpy(p + 12, &q.intensity, 4);
    std::memcpy(p + 16, &q.offset_ns, 4);
    p[20] = static_cast<char>(q.ring);
    p[21] = static_cast<char>(q.tag);
    p += kDefaultPointStride;
  }
  out.set_points(std::move(bytes));
  return out;
}

v1::CameraImage to_proto(const CameraImage& image) {
  v1::CameraImage out;
  out.set_stamp_ns(image.stamp);
  switch (image.encoding) {
    case ImageEncoding::kJpeg:
      out.set_encoding(v1::IMAGE_ENCODING_JPEG);
      break;
    case ImageEncoding::kPng:
      out.set_encoding(v1::IMAGE_ENCODING_PNG);
      break;
    case ImageEncoding::kRgb8:
      out.set_encoding(v1::IMAGE_ENCODING_RGB8);
      break;
    case ImageEncoding::kBgr8:
      out.set_encoding(v1::IMAGE_ENCODING_BGR8);
      break;
    case ImageEncoding::kMono8:
      out.set_encoding(v1::IMAGE_ENCODING_MONO8);
      break;
  }
  out.set_width(image.width);
  out.set_height(image.height);
  out.set_held_out(image.held_out);
  out.set_data(image.data.data(), image.data.size());
  return out;
}

v1::SensorConfig to_proto(const SensorConfig& c) {
  v1::SensorConfig out;
  out.set_name(c.name);
  out.set_camera_enabled(c.has_camera);
  if (c.has_camera) {
    auto* k = out.mutable_camera();
    k->set_model("pinhole");
    k->set_width(c.camera.width);
    k->set_height(c.camera.height);
    k->set_fx(c.camera.fx);
    k->set_fy(c.camera.fy);
    k->set_cx(c.camera.cx);
    k->set_cy(c.camera.cy);
    for (double d : c.camera.distortion)
      k->add_distortion(d);
    *out.mutable_t_imu_camera() = to_proto(c.T_imu_camera);
  }
  *out.mutable_t_imu_lidar() = to_proto(c.T_imu_lidar);
  auto* n = out.mutable_imu_noise();
  n->set_gyro_noise_density(c.imu_noise.gyro_noise_density);
  n->set_accel_noise_density(c.imu_noise.accel_noise_density);
  n->set_gyro_bias_random_walk(c.imu_noise.gyro_bias_random_walk);
  n->set_accel_bias_random_walk(c.imu_noise.accel_bias_random_walk);
  n->set_rate_hz(c.imu_noise.rate_hz);
  out.set_accel_unit(unit_to_proto(c.accel_unit));
  out.set_lidar_time_offset_ns(c.lidar_time_offset_ns);
  out.set_camera_time_offset_ns(c.camera_time_offset_ns);
  out.set_lidar_blind_range_m(c.lidar_blind_range_m);
  out.set_camera_rolling_shutter_readout_ns(c.camera_rolling_shutter_readout_ns);
  return out;
}

}  // namespace rmgs::sensors
