#include "storage/ply_points.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "storage/ply_header.hpp"

namespace rmgs::storage {
namespace {

using detail::PlyElement;
using detail::PlyFormat;
using detail::PlyHeader;
using detail::PlyProperty;
using detail::PlyType;

core::InputError error(const std::string& path, const std::string& what) {
  return core::InputError(path + ": " + what);
}

std::string row_name(const PlyElement& e, std::size_t row) {
  return "element '" + e.name + "' row " + std::to_string(row);
}

template <class T>
double as_double(const char* bytes) {
  T v;
  std::memcpy(&v, bytes, sizeof v);
  return static_cast<double>(v);
}

// The scalar of type t at p; its bytes are reversed first when `swap` (big-endian data).
double scalar_at(const char* p, PlyType t, bool swap) {
  char b[8];
  const std::size_t n = detail::ply_type_size(t);
  std::memcpy(b, p, n);
  if (swap) std::reverse(b, b + n);
  switch (t) {
    case PlyType::kInt8:
      return as_double<std::int8_t>(b);
    case PlyType::kUint8:
      return as_double<std::uint8_t>(b);
    case PlyType::kInt16:
      return as_double<std::int16_t>(b);
    case PlyType::kUint16:
      return as_double<std::uint16_t>(b);
    case PlyType::kInt32:
      return as_double<std::int32_t>(b);
    case PlyType::kUint32:
      return as_double<std::uint32_t>(b);
    case PlyType::kFloat32:
      return as_double<float>(b);
    case PlyType::kFloat64:
      break;
  }
  return as_double<double>(b);
}

// A list length: a whole number that fits the address space's item counts.
bool valid_list_count(double n) {
  return n >= 0 && n <= 4294967295.0 && n == std::floor(n);
}

// For each property of `e`: 0, 1, 2 for x, y, z, else -1.
using Axes = std::vector<int>;

// The rows of a binary body, read in order.
class BinaryBody {
 public:
  BinaryBody(const char* p, const char* end, bool swap, const std::string& path)
      : p_(p), end_(end), swap_(swap), path_(path) {}

  // At most this many rows of `e` fit in what is left (each needs its scalars and counts).
  std::size_t rows_that_fit(const PlyElement& e) const {
    std::size_t least = 0;
    for (const PlyProperty& p : e.properties)
      least += detail::ply_type_size(p.is_list ? p.count_type : p.type);
    return least == 0 ? std::numeric_limits<std::size_t>::max()
                      : static_cast<std::size_t>(end_ - p_) / least;
  }

  // Reads row `row` of `e`; properties with an axis go to xyz.
  void read_row(const PlyElement& e, std::size_t row, const Axes& axes, Eigen::Vector3d& xyz) {
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& prop = e.properties[k];
      if (!prop.is_list) {
        const char* at = take(detail::ply_type_size(prop.type), e, row);
        if (axes[k] >= 0) xyz[axes[k]] = scalar_at(at, prop.type, swap_);
        continue;
      }
      const double n =
          scalar_at(take(detail::ply_type_size(prop.count_type), e, row), prop.count_type, swap_);
      if (!valid_list_count(n))
        throw error(path_, row_name(e, row) + ", property '" + prop.name + "': bad list count " +
                               std::to_string(n));
      const std::size_t item = detail::ply_type_size(prop.type);
      if (n > static_cast<double>(static_cast<std::size_t>(end_ - p_) / item))
        throw truncated(e, row);
      take(static_cast<std::size_t>(n) * item, e, row);
    }
  }

 private:
  const char* take(std::size_t bytes, const PlyElement& e, std::size_t row) {
    if (static_cast<std::size_t>(end_ - p_) < bytes) throw truncated(e, row);
    const char* at = p_;
    p_ += bytes;
    return at;
  }
  core::InputError truncated(const PlyElement& e, std::size_t row) const {
    return error(path_, "truncated: element '" + e.name + "' has " + std::to_string(e.count) +
                            " rows, the data end in row " + std::to_string(row));
  }

  const char* p_;
  const char* end_;
  bool swap_;
  const std::string& path_;
};

// The rows of an ascii body, read in order (tokens need not follow the rows' lines).
class AsciiBody {
 public:
  AsciiBody(const char* p, std::size_t size, const std::string& path)
      : tokens_(p), size_(size), path_(path) {}

  // A row of P values takes at least 2P - 1 characters.
  std::size_t rows_that_fit(const PlyElement& e) const {
    return e.properties.empty() ? std::numeric_limits<std::size_t>::max()
                                : (size_ + 1) / (2 * e.properties.size());
  }

  void read_row(const PlyElement& e, std::size_t row, const Axes& axes, Eigen::Vector3d& xyz) {
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& prop = e.properties[k];
      const double v = number(e, row, prop);
      if (prop.is_list) {
        if (!valid_list_count(v))
          throw error(path_, row_name(e, row) + ", property '" + prop.name + "': bad list count '" +
                                 std::string(tok_) + "'");
        for (std::size_t j = 0; j < static_cast<std::size_t>(v); ++j)
          number(e, row, prop);
      } else if (axes[k] >= 0) {
        xyz[axes[k]] = v;
      }
    }
  }

 private:
  double number(const PlyElement& e, std::size_t row, const PlyProperty& prop) {
    if (!tokens_.next(tok_))
      throw error(path_, "truncated: element '" + e.name + "' has " + std::to_string(e.count) +
                             " rows, the data end in row " + std::to_string(row));
    double v = 0;
    if (!detail::parse_ply_number(tok_, v))
      throw error(path_, row_name(e, row) + ", property '" + prop.name + "': cannot parse '" +
                             std::string(tok_) + "'");
    return v;
  }

  detail::PlyTokens tokens_;
  std::size_t size_;
  const std::string& path_;
  std::string_view tok_;
};

std::size_t vertex_element(const PlyHeader& h, const std::string& path) {
  std::string names;
  for (std::size_t e = 0; e < h.elements.size(); ++e) {
    if (h.elements[e].name == "vertex") return e;
    names += (names.empty() ? "" : ", ") + h.elements[e].name;
  }
  throw error(path, "no 'vertex' element (elements: " + (names.empty() ? "none" : names) + ")");
}

Axes vertex_axes(const PlyElement& v, const std::string& path) {
  Axes axes(v.properties.size(), -1);
  for (int a = 0; a < 3; ++a) {
    const char name[2] = {"xyz"[a], '\0'};
    const int k = v.find(name);
    if (k < 0) throw error(path, std::string("the vertex element has no '") + name + "' property");
    if (v.properties[k].is_list)
      throw error(path, std::string("vertex property '") + name + "' is a list");
    axes[k] = a;
  }
  return axes;
}

template <class Body>
std::vector<Eigen::Vector3d> read_vertices(Body& body, const PlyHeader& h, std::size_t v,
                                           const Axes& axes) {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  for (std::size_t e = 0; e < v; ++e) {
    const PlyElement& el = h.elements[e];
    const Axes none(el.properties.size(), -1);
    for (std::size_t i = 0; i < el.count; ++i)
      body.read_row(el, i, none, xyz);
  }
  const PlyElement& vertex = h.elements[v];
  std::vector<Eigen::Vector3d> points;
  points.reserve(
      std::min(vertex.count, body.rows_that_fit(vertex)));  // a bogus count: no huge allocation
  for (std::size_t i = 0; i < vertex.count; ++i) {
    body.read_row(vertex, i, axes, xyz);
    points.push_back(xyz);
  }
  return points;
}

}  // namespace

std::vector<Eigen::Vector3d> read_ply_points(const std::string& path) {
  const detail::FileBytes file(path, std::numeric_limits<std::size_t>::max());
  const PlyHeader h = detail::parse_ply_header(file.view(), path);
  const std::size_t v = vertex_element(h, path);
  const Axes axes = vertex_axes(h.elements[v], path);
  const char* body = file.data() + h.header_bytes;
  const std::size_t size = file.size() - h.header_bytes;
  if (h.format == PlyFormat::kAscii) {
    AsciiBody ascii(body, size, path);
    return read_vertices(ascii, h, v, axes);
  }
  BinaryBody binary(body, body + size, h.format == PlyFormat::kBinaryBigEndian, path);
  return read_vertices(binary, h, v, axes);
}

}  // namespace rmgs::storage
