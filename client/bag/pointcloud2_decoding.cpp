#include "bag/pointcloud2_decoding.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.hpp"

namespace rmgs::bag {
namespace {

std::size_t type_size(std::uint8_t t) {
  switch (t) {
    case kInt8:
    case kUint8:
      return 1;
    case kInt16:
    case kUint16:
      return 2;
    case kInt32:
    case kUint32:
    case kFloat32:
      return 4;
    case kFloat64:
      return 8;
    default:
      return 0;
  }
}

bool is_integer(std::uint8_t t) {
  return t != kFloat32 && t != kFloat64;
}

template <class T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

long double read_value(const std::uint8_t* p, std::uint8_t t) {
  switch (t) {
    case kInt8:
      return load<std::int8_t>(p);
    case kUint8:
      return load<std::uint8_t>(p);
    case kInt16:
      return load<std::int16_t>(p);
    case kUint16:
      return load<std::uint16_t>(p);
    case kInt32:
      return load<std::int32_t>(p);
    case kUint32:
      return load<std::uint32_t>(p);
    case kFloat32:
      return load<float>(p);
    default:
      return load<double>(p);
  }
}

// Ring and tag are bytes in LidarPoint; out-of-range (or NaN) values saturate.
std::uint8_t to_byte(long double v) {
  if (!(v > 0)) return 0;
  return v >= 255 ? 255 : static_cast<std::uint8_t>(v);
}

[[noreturn]] void fail(const std::string& what) {
  throw core::InputError("PointCloud2: " + what);
}

const PointFieldDesc* find_field(const PointCloud2View& c,
                                 std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (const auto& f : c.fields)
      if (f.name == n) return &f;
  return nullptr;
}

long double unit_to_ns(const std::string& unit) {
  if (unit == "s") return 1e9L;
  if (unit == "ms") return 1e6L;
  if (unit == "us") return 1e3L;
  if (unit == "ns") return 1.0L;
  fail("unknown time unit '" + unit + "' (expected auto, s, ms, us or ns)");
}

}  // namespace

sensors::LidarScan decode_pointcloud2(const PointCloud2View& c, const std::string& time_field,
                                      const std::string& time_unit) {
  if (c.is_bigendian) fail("big-endian data is not supported");
  const std::uint64_t n = static_cast<std::uint64_t>(c.width) * c.height;
  if (n > 0) {
    if (c.point_step == 0) fail("point_step is 0");
    if (static_cast<std::uint64_t>(c.row_step) < static_cast<std::uint64_t>(c.width) * c.point_step)
      fail("row_step " + std::to_string(c.row_step) + " < width * point_step");
    if (static_cast<std::uint64_t>(c.row_step) * c.height > c.data_size)
      fail("data holds " + std::to_string(c.data_size) + " bytes, row_step * height needs " +
           std::to_string(static_cast<std::uint64_t>(c.row_step) * c.height));
  }
  for (const auto& f : c.fields) {
    const std::size_t sz = type_size(f.datatype);
    if (sz == 0) fail("field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype));
    if (f.offset + sz > c.point_step && n > 0)
      fail("field '" + f.name + "' lies outside point_step " + std::to_string(c.point_step));
  }

  const PointFieldDesc* fx = find_field(c, {"x"});
  const PointFieldDesc* fy = find_field(c, {"y"});
  const PointFieldDesc* fz = find_field(c, {"z"});
  if (!fx || !fy || !fz) fail("fields x, y and z are required");
  const PointFieldDesc* fi = find_field(c, {"intensity", "reflectivity"});
  const PointFieldDesc* fr = find_field(c, {"ring", "line"});
  const PointFieldDesc* ftag = find_field(c, {"tag"});
  const PointFieldDesc* ft = nullptr;
  if (time_field == "auto") {
    ft = find_field(c, {"t", "time", "timestamp", "offset_time"});
  } else if (!time_field.empty()) {
    ft = find_field(c, {time_field.c_str()});
    if (!ft) fail("configured time field '" + time_field + "' is not in the cloud");
  }

  sensors::LidarScan scan;
  scan.frame_id = c.frame_id;
  scan.points.reserve(n);
  std::vector<long double> times;  // raw values, scaled below once the unit is known
  if (ft) times.reserve(n);
  long double max_abs = 0;
  for (std::uint32_t row = 0; row < c.height; ++row) {
    const std::uint8_t* p = c.data + static_cast<std::size_t>(row) * c.row_step;
    for (std::uint32_t col = 0; col < c.width; ++col, p += c.point_step) {
      sensors::LidarPoint q;
      q.x = static_cast<float>(read_value(p + fx->offset, fx->datatype));
      q.y = static_cast<float>(read_value(p + fy->offset, fy->datatype));
      q.z = static_cast<float>(read_value(p + fz->offset, fz->datatype));
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
      if (fi) q.intensity = static_cast<float>(read_value(p + fi->offset, fi->datatype));
      if (fr) q.ring = to_byte(read_value(p + fr->offset, fr->datatype));
      if (ftag) q.tag = to_byte(read_value(p + ftag->offset, ftag->datatype));
      if (ft) {
        const long double t = read_value(p + ft->offset, ft->datatype);
        if (!std::isfinite(static_cast<double>(t))) fail("non-finite time in '" + ft->name + "'");
        times.push_back(t);
        max_abs = std::max(max_abs, std::fabs(t));
      }
      scan.points.push_back(q);
    }
  }
  if (!ft || scan.points.empty()) {
    scan.stamp = c.header_stamp;
    return scan;
  }

  long double scale = 1.0L;
  if (time_unit != "auto")
    scale = unit_to_ns(time_unit);
  else if (!is_integer(ft->datatype) && max_abs < 1e15L)
    scale = 1e9L;
  const bool absolute = max_abs * scale >= 1e17L;
  const long double base = absolute ? 0.0L : static_cast<long double>(c.header_stamp);
  std::vector<core::TimeNs> abs_ns(times.size());
  // Relative times keep the header stamp as a candidate start; absolute ones stand alone.
  core::TimeNs first = absolute ? std::numeric_limits<core::TimeNs>::max() : c.header_stamp;
  core::TimeNs last = absolute ? std::numeric_limits<core::TimeNs>::min() : c.header_stamp;
  for (std::size_t i = 0; i < times.size(); ++i) {
    abs_ns[i] = static_cast<core::TimeNs>(std::llround(base + times[i] * scale));
    first = std::min(first, abs_ns[i]);
    last = std::max(last, abs_ns[i]);
  }
  if (last - first > static_cast<core::TimeNs>(std::numeric_limits<std::uint32_t>::max()))
    fail("point times in '" + ft->name + "' span " + std::to_string((last - first) * 1e-9) +
         " s, more than a scan can hold (4.29 s); check pointcloud_time_unit");
  scan.stamp = first;
  for (std::size_t i = 0; i < times.size(); ++i)
    scan.points[i].offset_ns = static_cast<std::uint32_t>(abs_ns[i] - first);
  return scan;
}

}  // namespace rmgs::bag
