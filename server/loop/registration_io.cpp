#include "loop/registration_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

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

}  // namespace

std::vector<Eigen::Vector3d> read_point_cloud(const std::string& path) {
  if (!std::ifstream(path)) input_error(path, "cannot open the file");
  const std::string ext = lower_extension(path);
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  if (ext == "ply") {
    rc = pcl::io::loadPLYFile(path, blob);
  } else if (ext == "pcd") {
    rc = pcl::io::loadPCDFile(path, blob);
  } else {
    input_error(path, "unknown point cloud extension '" + ext + "' (expected .ply or .pcd)");
  }
  if (rc < 0) input_error(path, "not a readable " + ext + " file");
  for (const char* axis : {"x", "y", "z"}) {
    const bool present = std::any_of(blob.fields.begin(), blob.fields.end(),
                                     [&](const pcl::PCLPointField& f) { return f.name == axis; });
    if (!present) input_error(path, std::string("no '") + axis + "' field");
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  std::vector<Eigen::Vector3d> points;
  points.reserve(cloud.size());
  for (const auto& p : cloud) {
    const Eigen::Vector3d v(p.x, p.y, p.z);
    // (0, 0, 0) is how LiDAR drivers mark a missing return, not a point on a surface.
    if (v.allFinite() && !v.isZero(0.0)) points.push_back(v);
  }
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
