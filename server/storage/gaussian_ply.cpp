#include "storage/gaussian_ply.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "core/error.hpp"
#include "storage/ply_header.hpp"

namespace rmgs::storage {
namespace {

using detail::PlyElement;
using detail::PlyFormat;
using detail::PlyHeader;
using detail::PlyType;

// Enough of a file for its header: a header is far shorter.
constexpr std::size_t kHeaderBytes = std::size_t{1} << 20;

// The reader writes straight into the Eigen arrays as flat float arrays.
static_assert(sizeof(map::Gaussians::Vec3) == 3 * sizeof(float));
static_assert(sizeof(map::Gaussians::Vec4) == 4 * sizeof(float));

core::InputError error(const std::string& path, const std::string& what) {
  return core::InputError(path + ": " + what);
}

int degree_for_rest_count(std::size_t n_rest) {
  for (int d = 0; d <= map::kMaxShDegree; ++d)
    if (n_rest == 3 * static_cast<std::size_t>(map::sh_coeffs_for_degree(d) - 1)) return d;
  return -1;
}

// The Gaussian properties in INRIA order, without the (optional) normals.
std::vector<std::string> gaussian_fields(int degree) {
  const int rest = 3 * (map::sh_coeffs_for_degree(degree) - 1);
  std::vector<std::string> f = {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int j = 0; j < rest; ++j)
    f.push_back("f_rest_" + std::to_string(j));
  for (const char* n :
       {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    f.push_back(n);
  return f;
}

struct Layout {
  std::size_t vertex_element = 0;
  int sh_degree = 0;
  std::vector<std::string> fields;  // gaussian_fields(sh_degree)
  std::vector<int> prop_of_field;   // vertex property index of each field
  std::size_t body_offset = 0;      // binary: bytes from body start to the first vertex
};

Layout make_layout(const PlyHeader& h, const std::string& path) {
  if (h.format == PlyFormat::kBinaryBigEndian)
    throw error(path, "binary_big_endian PLY is not supported (use binary_little_endian or ascii)");
  Layout l;
  const PlyElement* v = nullptr;
  for (std::size_t e = 0; e < h.elements.size() && !v; ++e) {
    if (h.elements[e].name == "vertex") {
      v = &h.elements[e];
      l.vertex_element = e;
    } else if (h.format != PlyFormat::kAscii) {
      if (h.elements[e].has_list)
        throw error(path, "element '" + h.elements[e].name +
                              "' before 'vertex' has a list property (unsupported)");
      const auto& el = h.elements[e];
      if (el.stride && el.count > (static_cast<std::size_t>(-1) - l.body_offset) / el.stride)
        throw error(
            path, "element '" + el.name + "' count " + std::to_string(el.count) + " is too large");
      l.body_offset += el.count * el.stride;
    }
  }
  if (!v) throw error(path, "no 'vertex' element");
  if (h.format != PlyFormat::kAscii && v->has_list)
    throw error(path, "binary vertex element with a list property is not supported");
  if (v->find("packed_position") >= 0)
    throw error(path,
                "a compressed splat PLY (packed_position, packed_rotation, ...: the "
                "SuperSplat / PlayCanvas layout); decompress it to the INRIA layout first");
  std::size_t n_rest = 0;
  for (const auto& p : v->properties)
    if (p.name.rfind("f_rest_", 0) == 0) ++n_rest;
  l.sh_degree = degree_for_rest_count(n_rest);
  if (l.sh_degree < 0)
    throw error(path, std::to_string(n_rest) +
                          " f_rest_* properties; expected 0, 9, 24 or 45 (SH degree 0..3)");
  l.fields = gaussian_fields(l.sh_degree);
  for (const auto& name : l.fields) {
    const int idx = v->find(name);
    if (idx < 0) throw error(path, "missing vertex property '" + name + "'");
    const auto& p = v->properties[idx];
    if (p.is_list) throw error(path, "vertex property '" + name + "' is a list");
    if (p.type != PlyType::kFloat32 && p.type != PlyType::kFloat64)
      throw error(path, "vertex property '" + name + "' has type " + detail::ply_type_name(p.type) +
                            "; expected float or double");
    l.prop_of_field.push_back(idx);
  }
  return l;
}

// Allocates without touching, asks for huge pages, then lets resize() fault them in.
template <class V>
void reserve_huge(V& v, std::size_t n) {
  v.reserve(n);
  detail::advise_huge_pages(v.data(), n * sizeof(typename V::value_type));
}

// Sizes `g` for n Gaussians (zero-filled, then overwritten by the reader).
void allocate(map::Gaussians& g, std::size_t n) {
  reserve_huge(g.means, n);
  reserve_huge(g.log_scales, n);
  reserve_huge(g.rotations, n);
  reserve_huge(g.opacity_logits, n);
  reserve_huge(g.sh, n * g.sh_coeffs() * 3);
  g.resize(n);
}

// Where each field lands in the container: dst[i * stride].
struct Target {
  float* dst;
  std::size_t stride;
};

std::vector<Target> targets(map::Gaussians& g) {
  const std::size_t k = g.sh_coeffs();
  std::vector<Target> t;
  if (g.size() == 0) return t;  // no data() to point into; nothing is read
  float* means = g.means.data()->data();
  float* scales = g.log_scales.data()->data();
  float* rots = g.rotations.data()->data();
  for (int c = 0; c < 3; ++c)
    t.push_back({means + c, 3});
  for (int c = 0; c < 3; ++c)
    t.push_back({g.sh.data() + c, 3 * k});
  for (std::size_t c = 0; c < 3; ++c)  // channel-major in the file
    for (std::size_t j = 1; j < k; ++j)
      t.push_back({g.sh.data() + j * 3 + c, 3 * k});
  t.push_back({g.opacity_logits.data(), 1});
  for (int c = 0; c < 3; ++c)
    t.push_back({scales + c, 3});
  for (int c = 0; c < 4; ++c)
    t.push_back({rots + c, 4});
  return t;
}

std::string truncated(std::size_t want, std::size_t got) {
  return "truncated: expected " + std::to_string(want) + " vertices, file ends at vertex " +
         std::to_string(got);
}

std::string non_finite(std::size_t i, const std::string& field) {
  return "vertex " + std::to_string(i) + ": property '" + field +
         "' is not finite (or beyond float range)";
}

// Double to float; beyond float range gives inf (rejected as non-finite), as the plain cast
// would be undefined there.
float narrow(double d) {
  return std::abs(d) <= std::numeric_limits<float>::max() ? static_cast<float>(d)
                                                          : std::numeric_limits<float>::infinity();
}

void read_binary(const char* body, std::size_t body_size, const PlyElement& v, const Layout& l,
                 map::Gaussians& g, const std::string& path) {
  const std::size_t n = v.count, stride = v.stride;  // stride > 0: the fields exist
  // Check the size before allocating, so a bogus count cannot ask for terabytes.
  if (body_size / stride < n) throw error(path, truncated(n, body_size / stride));
  allocate(g, n);
  if (n == 0) return;
  struct Slot {
    std::size_t offset;
    bool f64;
    Target t;
  };
  std::vector<Slot> slots;
  const auto t = targets(g);
  for (std::size_t f = 0; f < l.fields.size(); ++f) {
    const auto& p = v.properties[l.prop_of_field[f]];
    slots.push_back({p.offset, p.type == PlyType::kFloat64, t[f]});
  }
  for (std::size_t i = 0; i < n; ++i) {
    const char* row = body + i * stride;
    for (std::size_t s = 0; s < slots.size(); ++s) {
      float x;
      if (!slots[s].f64) {
        std::memcpy(&x, row + slots[s].offset, sizeof x);
      } else {
        double d;
        std::memcpy(&d, row + slots[s].offset, sizeof d);
        x = narrow(d);
      }
      if (!std::isfinite(x)) throw error(path, non_finite(i, l.fields[s]));
      slots[s].t.dst[i * slots[s].t.stride] = x;
    }
  }
}

void read_ascii(const char* body, std::size_t body_size, const PlyHeader& h, const Layout& l,
                map::Gaussians& g, const std::string& path) {
  const PlyElement& v = h.elements[l.vertex_element];
  // A row of P values has at least P tokens, so at least 2P - 1 characters: a bound on the
  // rows present, so that a bogus count cannot ask for terabytes.
  allocate(g, std::min(v.count, (body_size + 1) / (2 * v.properties.size())));
  detail::PlyTokens tokens(body);
  std::string_view tok;
  // Consumes one element row; returns false at end of data. Numbers go to values[p].
  const auto row = [&](const PlyElement& e, std::vector<double>* values, std::size_t i) {
    for (std::size_t p = 0; p < e.properties.size(); ++p) {
      if (!tokens.next(tok)) return false;
      double x = 0;
      if (!detail::parse_ply_number(tok, x))
        throw error(path, "element '" + e.name + "' row " + std::to_string(i) + ", property '" +
                              e.properties[p].name + "': cannot parse '" + std::string(tok) + "'");
      if (e.properties[p].is_list) {
        if (x < 0 || x > 4294967295.0 || x != std::floor(x))
          throw error(path, "bad list count in '" + e.name + "'");
        for (std::size_t j = 0; j < static_cast<std::size_t>(x); ++j)
          if (!tokens.next(tok)) return false;
      } else if (values) {
        (*values)[p] = x;
      }
    }
    return true;
  };
  for (std::size_t e = 0; e < l.vertex_element; ++e)
    for (std::size_t i = 0; i < h.elements[e].count; ++i)
      if (!row(h.elements[e], nullptr, i))
        throw error(path, "truncated in element '" + h.elements[e].name + "'");
  const auto t = targets(g);
  std::vector<double> values(v.properties.size());
  for (std::size_t i = 0; i < v.count; ++i) {
    if (!row(v, &values, i) || i >= g.size()) throw error(path, truncated(v.count, i));
    for (std::size_t f = 0; f < l.fields.size(); ++f) {
      const float x = narrow(values[l.prop_of_field[f]]);
      if (!std::isfinite(x)) throw error(path, non_finite(i, l.fields[f]));
      t[f].dst[i * t[f].stride] = x;
    }
  }
}

void check_quaternions(const map::Gaussians& g, const std::string& path) {
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g.rotations[i].squaredNorm() == 0.0f)
      throw error(path, "vertex " + std::to_string(i) + ": quaternion rot_0..rot_3 has zero norm");
}

}  // namespace

map::Gaussians read_gaussian_ply(const std::string& path) {
  const detail::FileBytes b(path, static_cast<std::size_t>(-1));
  const PlyHeader h = detail::parse_ply_header(b.view(), path);
  const Layout l = make_layout(h, path);
  const PlyElement& v = h.elements[l.vertex_element];
  map::Gaussians g(l.sh_degree);
  const char* body = b.data() + h.header_bytes;
  const std::size_t avail = b.size() - h.header_bytes;
  if (h.format == PlyFormat::kAscii) {
    read_ascii(body, avail, h, l, g, path);
  } else {
    if (l.body_offset > avail) throw error(path, truncated(v.count, 0));
    read_binary(body + l.body_offset, avail - l.body_offset, v, l, g, path);
  }
  check_quaternions(g, path);
  return g;
}

bool is_gaussian_ply(const std::string& path) {
  const detail::FileBytes b(path, kHeaderBytes);
  try {
    const PlyHeader h = detail::parse_ply_header(b.view(), path);
    for (const PlyElement& e : h.elements)
      if (e.name == "vertex") return e.find("scale_0") >= 0 && e.find("rot_0") >= 0;
  } catch (const core::InputError&) {
    // Not a PLY header: not a Gaussian map either.
  }
  return false;
}

PlyInfo inspect_gaussian_ply(const std::string& path) {
  const detail::FileBytes b(path, kHeaderBytes);
  const PlyHeader h = detail::parse_ply_header(b.view(), path);
  const Layout l = make_layout(h, path);
  const PlyElement& v = h.elements[l.vertex_element];
  if (h.format != PlyFormat::kAscii) {
    const std::size_t avail = b.file_size() - h.header_bytes;
    const std::size_t rows = avail > l.body_offset ? (avail - l.body_offset) / v.stride : 0;
    if (rows < v.count) throw error(path, truncated(v.count, rows));
  }
  PlyInfo info;
  info.count = v.count;
  info.sh_degree = l.sh_degree;
  for (const auto& p : v.properties)
    info.properties.push_back(p.name);
  info.format = detail::ply_format_name(h.format);
  return info;
}

void write_gaussian_ply(const std::string& path, const map::Gaussians& g) {
  g.check_consistent();
  const std::size_t n = g.size(), k = g.sh_coeffs();
  for (std::size_t i = 0; i < n; ++i) {
    const float* sh = g.sh_of(i);
    bool ok = g.means[i].allFinite() && g.log_scales[i].allFinite() && g.rotations[i].allFinite() &&
              std::isfinite(g.opacity_logits[i]);
    for (std::size_t j = 0; j < 3 * k; ++j)
      ok = ok && std::isfinite(sh[j]);
    if (!ok || g.rotations[i].squaredNorm() == 0.0f)
      throw std::invalid_argument("write_gaussian_ply(" + path + "): Gaussian " +
                                  std::to_string(i) +
                                  " has a non-finite value or a zero quaternion");
  }

  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) + "\n";
  std::vector<std::string> props = {"x", "y", "z", "nx", "ny", "nz"};
  const auto fields = gaussian_fields(g.sh_degree);
  props.insert(props.end(), fields.begin() + 3, fields.end());
  for (const auto& p : props)
    header += "property float " + p + "\n";
  header += "end_header\n";

  // A unique temporary name beside the target, so the rename stays on one file system.
  static std::atomic<unsigned> counter{0};
  const std::string tmp =
      path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  std::FILE* f = std::fopen(tmp.c_str(), "wbx");  // x: O_EXCL, never through a planted link
  if (!f) throw error(path, std::string("cannot write: ") + std::strerror(errno));
  const auto fail = [&](const char* what) {
    const int err = errno;
    if (f) std::fclose(f);
    std::remove(tmp.c_str());
    return error(path, std::string(what) + ": " + std::strerror(err));
  };

  const std::size_t row_floats = props.size();
  const std::size_t chunk = 16384;  // rows per write: a few MB, bounded memory
  std::vector<float> buf(std::min(n, chunk) * row_floats);
  if (std::fwrite(header.data(), 1, header.size(), f) != header.size()) throw fail("write failed");
  for (std::size_t start = 0; start < n; start += chunk) {
    const std::size_t end = std::min(n, start + chunk);
    float* r = buf.data();
    for (std::size_t i = start; i < end; ++i, r += row_floats) {
      const float* sh = g.sh_of(i);
      for (int c = 0; c < 3; ++c) {
        r[c] = g.means[i][c];
        r[3 + c] = 0.0f;  // normals: unused by 3DGS
        r[6 + c] = sh[c];
        for (std::size_t j = 1; j < k; ++j)
          r[9 + c * (k - 1) + (j - 1)] = sh[j * 3 + c];
      }
      float* tail = r + 9 + 3 * (k - 1);
      tail[0] = g.opacity_logits[i];
      for (int c = 0; c < 3; ++c)
        tail[1 + c] = g.log_scales[i][c];
      for (int c = 0; c < 4; ++c)
        tail[4 + c] = g.rotations[i][c];
    }
    const std::size_t count = (end - start) * row_floats;
    if (std::fwrite(buf.data(), sizeof(float), count, f) != count) throw fail("write failed");
  }
  // Flush to disk before the rename, so a crash leaves the old file or the whole new one.
  if (std::fflush(f) != 0 || ::fsync(::fileno(f)) != 0) throw fail("flush failed");
  const int rc = std::fclose(f);
  f = nullptr;
  if (rc != 0) throw fail("close failed");
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw fail("rename failed");
  // Persist the rename too (best effort: some file systems refuse fsync on a directory).
  std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace rmgs::storage
