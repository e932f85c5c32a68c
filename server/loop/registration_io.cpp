#include "loop/registration_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "storage/ply_points.hpp"

namespace rmgs::loop {
namespace {

[[noreturn]] void input_error(const std::string& what, const std::string& problem) {
  throw core::InputError(what + ": " + problem);
}

std::string lower_extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// A coordinate stored as PCL datatype `type` (PCLPointField::INT8 .. FLOAT64) at p.
double coordinate_at(const std::uint8_t* p, std::uint8_t type) {
  const auto load = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  switch (type) {
    case pcl::PCLPointField::INT8:
      return load(std::int8_t{});
    case pcl::PCLPointField::UINT8:
      return load(std::uint8_t{});
    case pcl::PCLPointField::INT16:
      return load(std::int16_t{});
    case pcl::PCLPointField::UINT16:
      return load(std::uint16_t{});
    case pcl::PCLPointField::INT32:
      return load(std::int32_t{});
    case pcl::PCLPointField::UINT32:
      return load(std::uint32_t{});
    case pcl::PCLPointField::FLOAT32:
      return load(float{});
    default:
      return load(double{});
  }
}

// Why PCL could not load a PCD file, as far as its header tells (PCL prints its own reason
// to stderr as well).
std::string pcd_failure(const std::string& path) {
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_start = 0;
  if (pcl::PCDReader().readHeader(path, header, origin, orientation, version, data_type,
                                  data_start) < 0)
    return "not a PCD file, or a malformed PCD header";
  const std::uint64_t need = std::uint64_t{header.point_step} * header.width * header.height;
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (data_type == 1 && !ec && size < data_start + need)
    return "truncated: binary data of " + std::to_string(header.width * header.height) +
           " points need " + std::to_string(need) + " bytes after the header, the file has " +
           std::to_string(size - data_start);
  return std::string("the ") +
         (data_type == 0   ? "ascii"
          : data_type == 1 ? "binary"
                           : "compressed") +
         " data do not match the header (too few points, or corrupt)";
}

// x y z of every point of a PCD file, of any numeric type, as stored (NaN included).
std::vector<Eigen::Vector3d> read_pcd_points(const std::string& path) {
  if (!std::ifstream(path)) input_error(path, "cannot open the file");
  pcl::PCLPointCloud2 blob;
  if (pcl::io::loadPCDFile(path, blob) < 0) input_error(path, pcd_failure(path));
  if (std::uint64_t{blob.width} * blob.height == 0)
    input_error(path, "the header declares no points (WIDTH " + std::to_string(blob.width) +
                          ", HEIGHT " + std::to_string(blob.height) + ")");
  const pcl::PCLPointField* axes[3] = {};
  std::string names;
  for (const pcl::PCLPointField& f : blob.fields) {
    names += (names.empty() ? "" : " ") + f.name;
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, "xyz"[a])) axes[a] = &f;
  }
  for (int a = 0; a < 3; ++a) {
    if (!axes[a])
      input_error(path, std::string("no '") + "xyz"[a] + "' field (fields: " + names + ")");
    const std::size_t size = pcl::getFieldSize(axes[a]->datatype);
    if (size == 0 || axes[a]->offset + size > blob.point_step)
      input_error(path, "field '" + axes[a]->name + "' (type " + std::to_string(axes[a]->datatype) +
                            ", offset " + std::to_string(axes[a]->offset) +
                            ") does not fit a point of " + std::to_string(blob.point_step) +
                            " bytes");
  }
  if (blob.row_step < std::uint64_t{blob.width} * blob.point_step ||
      blob.data.size() < std::uint64_t{blob.row_step} * blob.height)
    input_error(path, "the data are shorter than WIDTH x HEIGHT points");
  std::vector<Eigen::Vector3d> points;
  points.reserve(std::size_t{blob.width} * blob.height);
  for (std::uint32_t row = 0; row < blob.height; ++row) {
    const std::uint8_t* p = blob.data.data() + std::size_t{row} * blob.row_step;
    for (std::uint32_t col = 0; col < blob.width; ++col, p += blob.point_step) {
      Eigen::Vector3d v;
      for (int a = 0; a < 3; ++a)
        v[a] = coordinate_at(p + axes[a]->offset, axes[a]->datatype);
      points.push_back(v);
    }
  }
  return points;
}

}  // namespace

std::vector<Eigen::Vector3d> read_point_cloud(const std::string& path) {
  const std::string ext = lower_extension(path);
  std::vector<Eigen::Vector3d> stored;
  if (ext == "ply") {
    stored = storage::read_ply_points(path);
  } else if (ext == "pcd") {
    stored = read_pcd_points(path);
  } else {
    if (!std::ifstream(path)) input_error(path, "cannot open the file");
    input_error(path, "unknown point cloud extension '" + ext + "' (expected .ply or .pcd)");
  }
  std::vector<Eigen::Vector3d> points;
  points.reserve(stored.size());
  for (const Eigen::Vector3d& v : stored)
    // (0, 0, 0) is how LiDAR drivers mark a missing return, not a point on a surface.
    if (v.allFinite() && !v.isZero(0.0)) points.push_back(v);
  if (points.empty()) input_error(path, "no point with finite coordinates");
  return points;
}

core::SE3 parse_transform(const std::string& text, const std::string& what) {
  std::string clean;
  clean.reserve(text.size());
  bool comment = false;
  for (const char c : text) {
    if (c == '#') comment = true;
    if (c == '\n') comment = false;
    clean.push_back(comment || c == ',' ? ' ' : c);
  }
  std::istringstream in(clean);
  std::vector<double> v;
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double x = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(x))
      input_error(what, "'" + token + "' is not a finite number");
    v.push_back(x);
  }
  if (v.size() != 16 && v.size() != 12)
    input_error(what, "expected 16 (4x4) or 12 (3x4) numbers, got " + std::to_string(v.size()));
  core::Mat4 T = core::Mat4::Identity();
  for (int r = 0; r < static_cast<int>(v.size()) / 4; ++r)
    for (int c = 0; c < 4; ++c)
      T(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
  if (v.size() == 16 && (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    input_error(what, "the last row must be 0 0 0 1");
  const core::Mat3 R = T.topLeftCorner<3, 3>();
  const double orthonormality = (R.transpose() * R - core::Mat3::Identity()).norm();
  if (orthonormality > 1e-4 || R.determinant() < 0)
    input_error(what, "the rotation block is not a rotation (|RᵀR − I| = " +
                          std::to_string(orthonormality) + ")");
  return core::SE3::from_matrix(T);
}

core::SE3 read_transform(const std::string& path) {
  std::ifstream in(path);
  if (!in) input_error(path, "cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_transform(ss.str(), path);
}

std::string format_transform_row_major(const core::SE3& T) {
  const core::Mat4 M = T.matrix();
  std::string s;
  char buf[32];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.9g", M(r, c) == 0.0 ? 0.0 : M(r, c));  // no "-0"
      if (!s.empty()) s += ' ';
      s += buf;
    }
  return s;
}

double rotation_error_deg(const core::SE3& a, const core::SE3& b) {
  return (a.inverse() * b).rotation().log().norm() * 180.0 / M_PI;
}

double translation_error_m(const core::SE3& a, const core::SE3& b) {
  return (a.inverse() * b).translation().norm();
}

}  // namespace rmgs::loop
