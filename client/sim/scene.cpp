// Scene primitives (boxes, prisms, cones) with texture coordinates, and the road centreline.
#include "sim/scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rmgs::sim {

using Eigen::Vector2d;
using Eigen::Vector2f;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

Vector2f xy(const Vector3d& p) {
  return Vector2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
}

double point_segment_distance(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

std::uint32_t Scene::add_material(const Material& m) {
  materials.push_back(m);
  return static_cast<std::uint32_t>(materials.size() - 1);
}

void Scene::add_triangle(const Vector3d& a, const Vector3d& b, const Vector3d& c,
                         const Vector2f& uv_a, const Vector2f& uv_b, const Vector2f& uv_c,
                         std::uint32_t material) {
  // Keep uvs parallel to vertices even if a caller filled vertices by hand before.
  uvs.resize(vertices.size(), Vector2f::Zero());
  const int base = static_cast<int>(vertices.size());
  vertices.push_back(a.cast<float>());
  vertices.push_back(b.cast<float>());
  vertices.push_back(c.cast<float>());
  uvs.push_back(uv_a);
  uvs.push_back(uv_b);
  uvs.push_back(uv_c);
  triangles.emplace_back(base, base + 1, base + 2);
  triangle_material.push_back(material);
}

void Scene::add_quad(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d,
                     const Vector2f& uv_a, const Vector2f& uv_b, const Vector2f& uv_c,
                     const Vector2f& uv_d, std::uint32_t material) {
  add_triangle(a, b, c, uv_a, uv_b, uv_c, material);
  add_triangle(a, c, d, uv_a, uv_c, uv_d, material);
}

void Scene::add_box(const Vector3d& center_xy_base, const Vector3d& size, double yaw,
                    std::uint32_t material) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Vector3d ex(0.5 * size.x() * c, 0.5 * size.x() * s, 0);
  const Vector3d ey(-0.5 * size.y() * s, 0.5 * size.y() * c, 0);
  const Vector3d up(0, 0, size.z());
  const Vector3d& o = center_xy_base;
  // Bottom corners counter-clockwise seen from above.
  const Vector3d b[4] = {o - ex - ey, o + ex - ey, o + ex + ey, o - ex + ey};
  const float z0 = static_cast<float>(o.z()), z1 = static_cast<float>(o.z() + size.z());
  float u = 0;  // runs around the perimeter so facade patterns continue over corners
  for (int i = 0; i < 4; ++i) {
    const Vector3d& p = b[i];
    const Vector3d& q = b[(i + 1) % 4];
    const float len = static_cast<float>((q - p).norm());
    add_quad(p, q, q + up, p + up, {u, z0}, {u + len, z0}, {u + len, z1}, {u, z1}, material);
    u += len;
  }
  add_quad(b[0] + up, b[1] + up, b[2] + up, b[3] + up, xy(b[0]), xy(b[1]), xy(b[2]), xy(b[3]),
           material);
  add_quad(b[0], b[3], b[2], b[1], xy(b[0]), xy(b[3]), xy(b[2]), xy(b[1]), material);
}

void Scene::add_cylinder(const Vector3d& p0, const Vector3d& p1, double radius, int sides,
                         std::uint32_t material) {
  const Vector3d axis_vec = p1 - p0;
  const double len = axis_vec.norm();
  if (len <= 0 || radius <= 0 || sides < 3) return;
  const Vector3d a = axis_vec / len;
  // (u, w, a) right-handed, so cos θ u + sin θ w turns counter-clockwise about a.
  const Vector3d helper = std::abs(a.z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitX();
  const Vector3d u = helper.cross(a).normalized();
  const Vector3d w = a.cross(u);
  auto ring = [&](int i) {
    const double th = 2.0 * kPi * i / sides;
    return Vector3d(radius * (std::cos(th) * u + std::sin(th) * w));
  };
  const float flen = static_cast<float>(len);
  for (int i = 0; i < sides; ++i) {
    const Vector3d r0 = ring(i), r1 = ring(i + 1);
    const float s0 = static_cast<float>(2.0 * kPi * radius * i / sides);
    const float s1 = static_cast<float>(2.0 * kPi * radius * (i + 1) / sides);
    add_quad(p0 + r0, p0 + r1, p1 + r1, p1 + r0, {s0, 0}, {s1, 0}, {s1, flen}, {s0, flen},
             material);
    const Vector2f c0(static_cast<float>(r0.dot(u)), static_cast<float>(r0.dot(w)));
    const Vector2f c1(static_cast<float>(r1.dot(u)), static_cast<float>(r1.dot(w)));
    add_triangle(p0, p0 + r1, p0 + r0, {0, 0}, c1, c0, material);
    add_triangle(p1, p1 + r0, p1 + r1, {0, 0}, c0, c1, material);
  }
}

void Scene::add_cone(const Vector3d& base_center, double radius, double height, int sides,
                     std::uint32_t material) {
  if (radius <= 0 || height <= 0 || sides < 3) return;
  const Vector3d apex = base_center + Vector3d(0, 0, height);
  const float slant = static_cast<float>(std::hypot(radius, height));
  for (int i = 0; i < sides; ++i) {
    const double t0 = 2.0 * kPi * i / sides, t1 = 2.0 * kPi * (i + 1) / sides;
    const Vector3d r0(radius * std::cos(t0), radius * std::sin(t0), 0);
    const Vector3d r1(radius * std::cos(t1), radius * std::sin(t1), 0);
    const float s0 = static_cast<float>(radius * t0), s1 = static_cast<float>(radius * t1);
    add_triangle(base_center + r0, base_center + r1, apex, {s0, 0}, {s1, 0},
                 {0.5f * (s0 + s1), slant}, material);
    add_triangle(base_center, base_center + r1, base_center + r0, xy(base_center),
                 xy(base_center + r1), xy(base_center + r0), material);
  }
}

RoadCenterline::RoadCenterline(const std::vector<Vector2d>& points) {
  for (const Vector2d& p : points) {
    if (points_.empty() || (p - points_.back()).norm() > 1e-9) points_.push_back(p);
  }
  while (points_.size() > 1 && (points_.front() - points_.back()).norm() <= 1e-9) {
    points_.pop_back();
  }
  if (points_.size() < 3) {
    throw std::invalid_argument("road centreline needs at least 3 distinct points");
  }
  cumulative_.assign(1, 0.0);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Vector2d& b = points_[(i + 1) % points_.size()];
    cumulative_.push_back(cumulative_.back() + (b - points_[i]).norm());
  }
}

RoadCenterline::Sample RoadCenterline::at(double s) const {
  const double total = length();
  s = std::fmod(s, total);
  if (s < 0) s += total;
  auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  std::size_t i =
      static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - cumulative_.begin() - 1, 0));
  i = std::min(i, points_.size() - 1);
  const Vector2d& a = points_[i];
  const Vector2d& b = points_[(i + 1) % points_.size()];
  const double seg = cumulative_[i + 1] - cumulative_[i];
  const double t = seg > 0 ? (s - cumulative_[i]) / seg : 0.0;
  Sample out;
  out.point = a + t * (b - a);
  out.tangent = (b - a).normalized();
  out.left = Vector2d(-out.tangent.y(), out.tangent.x());
  return out;
}

double RoadCenterline::distance(const Vector2d& p) const {
  double best = 1e300;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    best = std::min(best, point_segment_distance(p, points_[i], points_[(i + 1) % points_.size()]));
  }
  return best;
}

std::vector<Vector2d> rounded_rectangle_centerline(double size_x, double size_y,
                                                   double corner_radius, double spacing,
                                                   const Vector2d& center) {
  const double hx = 0.5 * size_x, hy = 0.5 * size_y;
  const double r = std::clamp(corner_radius, 0.0, std::min(hx, hy));
  const double lx = size_x - 2 * r, ly = size_y - 2 * r;
  const double arc = 0.5 * kPi * r;
  const double total = 2 * lx + 2 * ly + 4 * arc;
  if (total <= 0 || spacing <= 0) throw std::invalid_argument("degenerate rounded rectangle");
  // Pieces counter-clockwise from the start of the bottom straight (heading +x).
  const double len[4] = {lx, ly, lx, ly};
  const Vector2d corner[4] = {
      {hx - r, -hy + r}, {hx - r, hy - r}, {-hx + r, hy - r}, {-hx + r, -hy + r}};
  const Vector2d start[4] = {{-hx + r, -hy}, {hx, -hy + r}, {hx - r, hy}, {-hx, hy - r}};
  const Vector2d dir[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  const int n = std::max(8, static_cast<int>(std::lround(total / spacing)));
  std::vector<Vector2d> out;
  out.reserve(n);
  for (int k = 0; k < n; ++k) {
    double s = total * k / n;
    for (int side = 0; side < 4; ++side) {
      if (s <= len[side]) {
        out.push_back(center + start[side] + s * dir[side]);
        break;
      }
      s -= len[side];
      if (s <= arc || side == 3) {
        const double th = -0.5 * kPi + side * 0.5 * kPi + std::min(s, arc) / std::max(r, 1e-12);
        out.push_back(center + corner[side] + r * Vector2d(std::cos(th), std::sin(th)));
        break;
      }
      s -= arc;
    }
  }
  return out;
}

}  // namespace rmgs::sim
