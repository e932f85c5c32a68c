#include "sim/movers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "sim/ray_caster.hpp"

namespace rmgs::sim {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr std::size_t kGroup = 16;  // rays culled together (a packet)

double wrap_angle(double a) {
  return std::remainder(a, 2 * M_PI);
}

// Nearest entry t in (0, t_max] of a body-frame ray into a part, with the body-frame normal
// (unit, facing the ray); false on a miss.
bool intersect_box(const MoverPart& p, const Vector3f& o, const Vector3f& d, float t_max, float& t,
                   Vector3f& n) {
  float t0 = 0, t1 = t_max;
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    const float lo = p.center[k] - p.size[k], hi = p.center[k] + p.size[k];
    if (std::abs(d[k]) < 1e-12f) {
      if (o[k] < lo || o[k] > hi) return false;
      continue;
    }
    float a = (lo - o[k]) / d[k], b = (hi - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    if (a > t0) {
      t0 = a;
      axis = k;
    }
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  if (axis < 0) return false;  // the origin is inside the box: no surface ahead to report
  t = t0;
  n = Vector3f::Zero();
  n[axis] = d[axis] > 0 ? -1.0f : 1.0f;
  return true;
}

// A vertical cylinder (axis foot p.center, radius p.size.x(), height p.size.z()).
bool intersect_cylinder(const MoverPart& p, const Vector3f& o, const Vector3f& d, float t_max,
                        float& t, Vector3f& n) {
  const float r = p.size.x(), z0 = p.center.z(), z1 = p.center.z() + p.size.z();
  const float ox = o.x() - p.center.x(), oy = o.y() - p.center.y();
  float best = std::numeric_limits<float>::infinity();
  const float a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-12f) {  // the side
    const float b = ox * d.x() + oy * d.y(), c = ox * ox + oy * oy - r * r;
    const float disc = b * b - a * c;
    if (disc >= 0) {
      const float ts = (-b - std::sqrt(disc)) / a;
      const float z = o.z() + ts * d.z();
      if (ts > 0 && ts <= t_max && z >= z0 && z <= z1) {
        best = ts;
        n = Vector3f(ox + ts * d.x(), oy + ts * d.y(), 0) / r;
      }
    }
  }
  if (std::abs(d.z()) > 1e-12f) {  // the caps
    for (const float zc : {z0, z1}) {
      const float tc = (zc - o.z()) / d.z();
      const float x = ox + tc * d.x(), y = oy + tc * d.y();
      if (tc > 0 && tc <= t_max && tc < best && x * x + y * y <= r * r) {
        best = tc;
        n = Vector3f(0, 0, d.z() > 0 ? -1.0f : 1.0f);
      }
    }
  }
  if (!std::isfinite(best)) return false;
  t = best;
  return true;
}

bool intersect_part(const MoverPart& p, const Vector3f& o, const Vector3f& d, float t_max, float& t,
                    Vector3f& n) {
  return p.kind == MoverPart::kBox ? intersect_box(p, o, d, t_max, t, n)
                                   : intersect_cylinder(p, o, d, t_max, t, n);
}

// A ray in a mover's body frame at the ray's time: origin o, direction d, and the cosine
// and sine of the mover's heading (body to world: rotate by +yaw about z).
struct BodyRay {
  Vector3f o, d;
  float c = 1, s = 0;
};

// False where the mover is absent at the ray's time.
bool body_ray(const Mover& mover, const Ray& ray, BodyRay& b) {
  Vector3d pos;
  double yaw = 0;
  if (!mover.pose(ray.time_s, pos, yaw)) return false;
  const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
  const Vector3f w = ray.origin - pos.cast<float>();
  // World to body: rotate by -yaw about z.
  b.o = Vector3f(c * w.x() + s * w.y(), -s * w.x() + c * w.y(), w.z());
  b.d = Vector3f(c * ray.direction.x() + s * ray.direction.y(),
                 -s * ray.direction.x() + c * ray.direction.y(), ray.direction.z());
  b.c = c;
  b.s = s;
  return true;
}

// Whether some part of `mover` at its pose lies along `ray` within (0, t_max]: the first
// part hit answers (an occlusion needs no nearest hit).
bool mover_blocks(const Mover& mover, const Ray& ray, float t_max) {
  BodyRay b;
  if (!body_ray(mover, ray, b)) return false;
  float t = 0;
  Vector3f n;
  for (const MoverPart& part : mover.parts)
    if (intersect_part(part, b.o, b.d, t_max, t, n)) return true;
  return false;
}

// The nearest part of `mover` at its pose along `ray` within (0, t_max]; `hit` is left as
// it was on a miss.
bool intersect_mover(const Mover& mover, const Ray& ray, float t_max, Hit& hit) {
  BodyRay b;
  if (!body_ray(mover, ray, b)) return false;
  const float c = b.c, s = b.s;
  bool found = false;
  for (std::size_t k = 0; k < mover.parts.size(); ++k) {
    float t = 0;
    Vector3f n;
    if (!intersect_part(mover.parts[k], b.o, b.d, t_max, t, n)) continue;
    found = true;
    t_max = t;
    hit.valid = true;
    hit.distance = t;
    hit.point = ray.origin + t * ray.direction;
    hit.normal = Vector3f(c * n.x() - s * n.y(), s * n.x() + c * n.y(), n.z());
    hit.triangle = static_cast<std::uint32_t>(k);
    hit.material = 0;
    hit.u = b.o.z() + t * b.d.z();
    hit.v = 0;
  }
  return found;
}

// Bottom and top of a part, body frame, m.
Eigen::Vector2f part_z_range(const MoverPart& p) {
  return p.kind == MoverPart::kBox
             ? Eigen::Vector2f(p.center.z() - p.size.z(), p.center.z() + p.size.z())
             : Eigen::Vector2f(p.center.z(), p.center.z() + p.size.z());
}

// Whether the sphere (centre, radius) can hold a hit of `ray` nearer than t_max.
bool meets_sphere(const Ray& ray, const Vector3f& centre, float radius, float t_max) {
  const Vector3f w = centre - ray.origin;
  const float tc = w.dot(ray.direction);
  if (tc < -radius || tc - radius > t_max) return false;
  return w.squaredNorm() - tc * tc <= radius * radius;
}

// A group of rays bounded as a whole: their times, a sphere around their origins and a cone
// around their directions. A solid outside the cone swept by the origins' sphere meets
// none of them: one test per mover and group instead of one per ray.
struct RayGroup {
  std::size_t active = 0;  // rays with max_range >= 0
  double t_lo = 0, t_hi = 0;
  Vector3f origin = Vector3f::Zero();
  float origin_radius = 0;
  Vector3f axis = Vector3f::UnitZ();
  float cos_half_angle = -1;                    // -1: every direction
  float half_angle = static_cast<float>(M_PI);  // acos(cos_half_angle), rad

  double t_mid() const { return 0.5 * (t_lo + t_hi); }
  bool may_meet(const Vector3f& centre, float radius) const {
    const Vector3f w = centre - origin;
    const float r = radius + origin_radius, len = w.norm();
    if (len <= r || cos_half_angle <= -1) return true;
    const float angle = std::acos(std::clamp(w.dot(axis) / len, -1.0f, 1.0f));
    return angle <= half_angle + std::asin(r / len);
  }
};

RayGroup bound_group(const Ray* rays, std::size_t m) {
  RayGroup g;
  g.t_lo = std::numeric_limits<double>::infinity();
  g.t_hi = -g.t_lo;
  Vector3f sum_o = Vector3f::Zero(), sum_d = Vector3f::Zero();
  for (std::size_t i = 0; i < m; ++i) {
    if (rays[i].max_range < 0) continue;
    ++g.active;
    g.t_lo = std::min(g.t_lo, rays[i].time_s);
    g.t_hi = std::max(g.t_hi, rays[i].time_s);
    sum_o += rays[i].origin;
    sum_d += rays[i].direction;
  }
  if (g.active == 0) return g;
  g.origin = sum_o / static_cast<float>(g.active);
  const bool cone = sum_d.norm() > 1e-3f * static_cast<float>(g.active);
  if (cone) g.axis = sum_d.normalized();
  float cos_min = 1;
  for (std::size_t i = 0; i < m; ++i) {
    if (rays[i].max_range < 0) continue;
    g.origin_radius = std::max(g.origin_radius, (rays[i].origin - g.origin).norm());
    cos_min = std::min(cos_min, rays[i].direction.dot(g.axis));
  }
  // A margin for float round-off in the angles.
  g.cos_half_angle = cone && cos_min > 0 ? std::max(-1.0f, cos_min - 1e-6f) : -1.0f;
  g.half_angle = std::acos(g.cos_half_angle);
  g.origin_radius += 1e-4f;
  return g;
}

}  // namespace

bool Mover::pose(double t, Vector3d& position, double& yaw) const {
  const double x = (t - start_s) / step_s;
  if (samples.size() < 2 || !(x >= 0) || x > static_cast<double>(samples.size() - 1)) return false;
  const std::size_t k = std::min(static_cast<std::size_t>(x), samples.size() - 2);
  const MoverSample &a = samples[k], &b = samples[k + 1];
  if (!a.present || !b.present) return false;
  const double f = x - static_cast<double>(k);
  position = a.position + f * (b.position - a.position);
  yaw = a.yaw + f * wrap_angle(b.yaw - a.yaw);
  return true;
}

float Mover::bound_height() const {
  float top = 0;
  for (const MoverPart& p : parts)
    top = std::max(top, part_z_range(p).y());
  return 0.5f * top;
}

float Mover::bound_radius() const {
  const float h = bound_height();
  float r = 0;
  for (const MoverPart& p : parts) {
    // The farthest corner of the part's bounding box from the sphere centre (0, 0, h).
    const float half_y = p.kind == MoverPart::kBox ? p.size.y() : p.size.x();
    const Eigen::Vector2f z = part_z_range(p);
    const float dx = std::abs(p.center.x()) + p.size.x(), dy = std::abs(p.center.y()) + half_y;
    const float dz = std::max(std::abs(z.x() - h), std::abs(z.y() - h));
    r = std::max(r, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  return r;
}

double Mover::max_speed() const {
  double v = 0;
  for (std::size_t k = 1; k < samples.size(); ++k)
    v = std::max(v, (samples[k].position - samples[k - 1].position).norm() / step_s);
  return v;
}

MovingWorld::MovingWorld(std::vector<Mover> movers) : movers_(std::move(movers)) {
  bounds_.reserve(movers_.size());
  for (const Mover& m : movers_) {
    const double last = m.start_s + m.step_s * static_cast<double>(m.samples.size() - 1);
    bounds_.push_back({m.bound_radius(), m.bound_height(), m.max_speed(), m.start_s, last});
  }
}

template <class Visit>
void MovingWorld::visit_near(const Ray* rays, std::size_t m, Visit&& visit) const {
  const RayGroup g = bound_group(rays, m);
  if (g.active == 0) return;
  for (std::size_t j = 0; j < movers_.size(); ++j) {
    const Bound& b = bounds_[j];
    if (g.t_hi < b.first_s || g.t_lo > b.last_s) continue;
    Vector3d pos;
    double yaw = 0;
    // Absent at the group's middle and both ends: absent over it (presence changes at
    // samples 0.1 s or more apart, a group spans well under 1 ms).
    const Mover& mover = movers_[j];
    if (!mover.pose(g.t_mid(), pos, yaw) && !mover.pose(g.t_lo, pos, yaw) &&
        !mover.pose(g.t_hi, pos, yaw))
      continue;
    const Vector3f centre = (pos + Vector3d(0, 0, b.height)).cast<float>();
    const float radius = b.radius + static_cast<float>(b.speed * (g.t_hi - g.t_lo)) + 0.01f;
    if (g.may_meet(centre, radius) && !visit(j, centre, radius)) return;
  }
}

void MovingWorld::intersect(const Ray* rays, std::size_t n, Hit* hits) const {
  for (std::size_t base = 0; base < n; base += kGroup) {
    const std::size_t end = base + std::min(kGroup, n - base);
    visit_near(rays + base, end - base, [&](std::size_t j, const Vector3f& centre, float radius) {
      for (std::size_t i = base; i < end; ++i) {
        const Ray& ray = rays[i];
        if (ray.max_range < 0) continue;
        Hit& hit = hits[i];
        const float t_max = hit.valid ? hit.distance : ray.max_range;
        if (!meets_sphere(ray, centre, radius, t_max)) continue;
        if (intersect_mover(movers_[j], ray, t_max, hit)) hit.mover = static_cast<std::int32_t>(j);
      }
      return true;
    });
  }
}

void MovingWorld::occludes(const Ray* rays, std::size_t n, std::uint8_t* out) const {
  for (std::size_t base = 0; base < n; base += kGroup) {
    const std::size_t end = base + std::min(kGroup, n - base);
    std::size_t open = 0;  // rays of the group still to test
    for (std::size_t i = base; i < end; ++i)
      open += rays[i].max_range >= 0 && !out[i];
    if (open == 0) continue;
    // The group is bounded with its blocked rays too: every ray meets the culls it meets
    // in intersect, so the answers are those of a nearest-hit search.
    visit_near(rays + base, end - base, [&](std::size_t j, const Vector3f& centre, float radius) {
      for (std::size_t i = base; i < end; ++i) {
        const Ray& ray = rays[i];
        if (ray.max_range < 0 || out[i]) continue;
        if (!meets_sphere(ray, centre, radius, ray.max_range)) continue;
        if (!mover_blocks(movers_[j], ray, ray.max_range)) continue;
        out[i] = 1;
        --open;
      }
      return open > 0;
    });
  }
}

bool MovingWorld::occludes(const Ray& ray) const {
  std::uint8_t blocked = 0;
  occludes(&ray, 1, &blocked);
  return blocked != 0;
}

SurfaceSample MovingWorld::surface(const Hit& hit) const {
  const Mover& m = movers_.at(static_cast<std::size_t>(hit.mover));
  const MoverPart& p = m.parts.at(hit.triangle);
  return {p.albedo, p.reflectivity};
}

}  // namespace rmgs::sim
