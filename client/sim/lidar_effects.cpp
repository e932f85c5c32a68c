#include "sim/lidar_effects.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "core/error.hpp"
#include "sim/noise.hpp"
#include "sim/ray_caster.hpp"

namespace rmgs::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
// A sub-ray this far off the centre hit's plane sees another surface: well above the
// centimetres a faceted curved surface deviates within one footprint.
constexpr double kEdgeDepthM = 0.05;

void require(bool ok, const std::string& what) {
  if (!ok) throw core::InputError("LiDAR effects: " + what);
}

Ray offset_ray(const Ray& ray, const Eigen::Vector3f& axis, double angle) {
  Ray r = ray;
  r.direction = (ray.direction + static_cast<float>(std::tan(angle)) * axis).normalized();
  return r;
}

bool off_surface(const Hit& centre, const Hit& sub) {
  return sub.valid && std::abs(centre.normal.dot(sub.point - centre.point)) > kEdgeDepthM;
}

// Casts rays at `fractions` of the divergence off the centre of beams `beams`.
std::vector<Hit> cast_offsets(const RayCaster& caster, double divergence, const Ray* rays,
                              const Eigen::Vector3f* axes, const std::vector<std::size_t>& beams,
                              const double (&fractions)[2]) {
  std::vector<Ray> sub;
  sub.reserve(2 * beams.size());
  for (const std::size_t i : beams)
    for (const double f : fractions)
      sub.push_back(offset_ray(rays[i], axes[i], f * divergence));
  std::vector<Hit> hits(sub.size());
  caster.cast(sub.data(), sub.size(), hits.data());
  return hits;
}

double azimuth_deg(const Eigen::Vector3d& d) {
  return std::atan2(d.y(), d.x()) / kDeg;
}
double elevation_deg(const Eigen::Vector3d& d) {
  return std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDeg;
}

}  // namespace

void validate_lidar_effects(const LidarEffects& e, double min_range_m, int points_per_scan) {
  const double values[] = {e.beam_divergence_deg,  e.dark_range_bias_m,
                           e.blooming_radius_deg,  e.spurious_points_per_scan,
                           e.spurious_max_range_m, e.body_half_azimuth_deg,
                           e.body_range_m};
  for (const double v : values)
    require(std::isfinite(v) && v >= 0, "every value but body_max_elevation_deg must be >= 0");
  require(std::isfinite(e.body_max_elevation_deg) && std::abs(e.body_max_elevation_deg) <= 90,
          "body_max_elevation_deg must be in [-90, 90]");
  require(e.beam_divergence_deg <= 10 && e.blooming_radius_deg <= 10,
          "beam_divergence_deg and blooming_radius_deg must be at most 10");
  require(e.spurious_points_per_scan <= points_per_scan,
          "spurious_points_per_scan exceeds the points per scan");
  require(e.spurious_points_per_scan == 0 || e.spurious_max_range_m > min_range_m,
          "spurious_max_range_m must exceed the minimum range " + std::to_string(min_range_m));
}

Eigen::Vector3d elevation_axis(const Eigen::Vector3d& d) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ() - d.z() * d;
  return up.norm() > 1e-9 ? up.normalized() : d.unitOrthogonal();
}

void mix_depth_edges(const RayCaster& caster, double divergence_deg, const Ray* rays,
                     const Eigen::Vector3f* axes, std::size_t n, Hit* hits) {
  const double div = divergence_deg * kDeg;
  // The footprint's ends first: a depth edge inside the footprint shows in one of them
  // unless the nearer surface is thinner than the footprint.
  std::vector<std::size_t> all, edges;
  for (std::size_t i = 0; i < n; ++i)
    if (hits[i].valid) all.push_back(i);
  const std::vector<Hit> outer = cast_offsets(caster, div, rays, axes, all, {-0.4, 0.4});
  std::vector<std::size_t> edge_slot;
  for (std::size_t j = 0; j < all.size(); ++j) {
    const Hit& c = hits[all[j]];
    if (off_surface(c, outer[2 * j]) || off_surface(c, outer[2 * j + 1])) {
      edges.push_back(all[j]);
      edge_slot.push_back(j);
    }
  }
  const std::vector<Hit> inner = cast_offsets(caster, div, rays, axes, edges, {-0.2, 0.2});
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const std::size_t j = edge_slot[e];
    const Hit* samples[] = {&outer[2 * j], &outer[2 * j + 1], &inner[2 * e], &inner[2 * e + 1]};
    double sum = hits[edges[e]].distance;
    int count = 1;
    for (const Hit* s : samples)
      if (s->valid) {
        sum += s->distance;
        ++count;
      }
    hits[edges[e]].distance = static_cast<float>(sum / count);
  }
}

double dark_range_bias(const LidarEffects& e, double reflectivity) {
  return e.dark_range_bias_m * std::clamp(1.0 - reflectivity / 100.0, 0.0, 1.0);
}

bool is_retro_reflector(const Material& m, float rho) {
  switch (m.kind) {
    case SurfaceKind::kClutter:
      return m.pattern_seed % 4 == 3;  // road sign (clutter style 3)
    case SurfaceKind::kRoad:
      return rho > 0.45f;  // paint reads 0.6..0.85, asphalt below 0.3
    case SurfaceKind::kPole:
      return rho > 0.75f;  // the white band reads 0.9, paint below 0.6
    default:
      return false;
  }
}

double retro_reflectivity(double rho_sqrt_cos) {
  return 151.0 + 104.0 * std::clamp(rho_sqrt_cos, 0.0, 1.0);
}

std::vector<Bloom> blooming(const LidarEffects& e, const std::vector<BloomShot>& shots) {
  std::vector<Bloom> out;
  const double radius = e.blooming_radius_deg;
  if (radius <= 0) return out;
  // Reflector shots in (azimuth, elevation) cells of the radius; a neighbour within the
  // radius lies within 2 cells (an azimuth degree is ≥ cos 39° of an angle degree in the
  // Avia field of view).
  const auto cell = [radius](double deg) {
    return static_cast<std::int64_t>(std::floor(deg / radius));
  };
  const auto key = [](std::int64_t a, std::int64_t b) { return a * 1000003 + b; };
  std::unordered_map<std::int64_t, std::vector<std::size_t>> reflectors;
  for (std::size_t k = 0; k < shots.size(); ++k)
    if (shots[k].retro)
      reflectors[key(cell(azimuth_deg(shots[k].direction_l)),
                     cell(elevation_deg(shots[k].direction_l)))]
          .push_back(k);
  if (reflectors.empty()) return out;
  const double cos_radius = std::cos(radius * kDeg);
  for (std::size_t k = 0; k < shots.size(); ++k) {
    const BloomShot& s = shots[k];
    if (s.retro) continue;
    const std::int64_t ca = cell(azimuth_deg(s.direction_l)),
                       ce = cell(elevation_deg(s.direction_l));
    double best_cos = cos_radius;
    const BloomShot* best = nullptr;
    for (std::int64_t da = -2; da <= 2; ++da)
      for (std::int64_t de = -2; de <= 2; ++de) {
        const auto it = reflectors.find(key(ca + da, ce + de));
        if (it == reflectors.end()) continue;
        for (const std::size_t r : it->second) {
          const double c = s.direction_l.dot(shots[r].direction_l);
          if (c < best_cos) continue;
          best_cos = c;
          best = &shots[r];
        }
      }
    if (!best || (s.returned && s.range <= best->range)) continue;
    const double angle = std::acos(std::min(best_cos, 1.0)) / kDeg;
    out.push_back({k, best->range, std::max(1.0, 0.2 * best->reflectivity * (1 - angle / radius))});
  }
  return out;
}

bool in_body(const LidarEffects& e, const Eigen::Vector3d& d) {
  return e.body_range_m > 0 && elevation_deg(d) < e.body_max_elevation_deg &&
         std::abs(azimuth_deg(d)) < e.body_half_azimuth_deg;
}

double spurious_range(const LidarEffects& e, double min_range_m, int points_per_scan,
                      std::uint64_t key) {
  if (hashed_uniform(key, 0) >= e.spurious_points_per_scan / points_per_scan) return -1;
  return min_range_m + (e.spurious_max_range_m - min_range_m) * hashed_uniform(key, 1);
}

double spurious_reflectivity(std::uint64_t key) {
  return std::round(2 + 8 * hashed_uniform(key, 2));
}

}  // namespace rmgs::sim
