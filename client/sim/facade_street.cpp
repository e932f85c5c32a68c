// build_facade_street: a street lined with identical buildings, one every bay along the road
// on both sides (the `facades` preset). Everything repeats with the bay: the buildings
// (same box, same facade material, texture coordinates starting at the same corner), a lamp
// post in front of each, and the road's texture coordinates along it restart every bay; the
// ground is untextured. A scan or an image taken in one bay is then nearly that of the next:
// a registration against the neighbouring bay fits about as well as the true one.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/campus_placement.hpp"
#include "sim/scene.hpp"

namespace rmgs::sim {
namespace campus {

using Eigen::Vector2d;
using Eigen::Vector2f;
using Eigen::Vector3d;

namespace {

constexpr double kGroundSkirt = 1000.0;  // metres of bare ground around the street
constexpr double kRoadStep = 1.0;        // road quads about this long (whole per bay)
constexpr double kLampRadius = 0.08, kLampHeight = 4.5;

void check(const FacadeStreetSpec& f) {
  if (!(f.bay_m > 0) || !(f.width_m > 0) || !(f.width_m < f.bay_m) || !(f.depth_m > 0) ||
      !(f.height_m > 0) || !(f.setback_m >= 0) || !(f.lamp_offset_m >= 0) ||
      !(f.lamp_offset_m < f.setback_m)) {
    throw std::invalid_argument(
        "facade street: need bay_m > width_m > 0, depth_m > 0, height_m > 0 and "
        "0 <= lamp_offset_m < setback_m");
  }
}

// The road as quads along the centreline; u (along) restarts every bay, v is the lateral
// offset, so the asphalt and its markings repeat with the bay (a whole number of bays).
void add_bay_road(Scene& scene, const RoadCenterline& road, double hw, double bay,
                  std::uint32_t material) {
  const int per_bay = std::max(1, static_cast<int>(std::round(bay / kRoadStep)));
  const double step = bay / per_bay;
  const auto n = static_cast<int>(std::lround(road.length() / step));
  const double zr = kRoadSurfaceHeight;
  const float fhw = static_cast<float>(hw);
  auto edge = [&](double s, double side) {
    const RoadCenterline::Sample c = road.at(s);
    const Vector2d p = c.point + side * hw * c.left;
    return Vector3d(p.x(), p.y(), zr);
  };
  for (int k = 0; k < n; ++k) {
    const double s0 = k * step, s1 = std::min((k + 1) * step, road.length());
    const float u0 = static_cast<float>((k % per_bay) * step);
    const float u1 = u0 + static_cast<float>(s1 - s0);
    scene.add_quad(edge(s0, -1), edge(s1, -1), edge(s1, 1), edge(s0, 1), {u0, -fhw}, {u1, -fhw},
                   {u1, fhw}, {u0, fhw}, material);
  }
}

}  // namespace
}  // namespace campus

double facade_bay_pitch(const FacadeStreetSpec& spec, double road_length) {
  return road_length / std::max(1.0, std::round(road_length / spec.bay_m));
}

namespace campus {

Scene build_facade_street(const CampusLayout& layout) {
  const FacadeStreetSpec& spec = layout.facade_street;
  check(spec);
  if (!layout.corridors.empty()) {
    throw std::invalid_argument("facade street: corridors are not supported");
  }
  const RoadCenterline road(layout.road_centerline);
  Scene scene;
  scene.layout = layout;
  Rng rng(layout.seed);
  const double hw = layout.road_half_width;

  auto mat = [&](SurfaceKind k, Eigen::Vector3f rgb, float refl, std::uint32_t pattern_seed) {
    Material m;
    m.kind = k;
    m.base_rgb = rgb;
    m.reflectivity = refl;
    m.pattern_seed = pattern_seed;
    m.road_half_width = static_cast<float>(hw);
    return scene.add_material(m);
  };
  using V = Eigen::Vector3f;
  const std::uint32_t ground = mat(SurfaceKind::kGround, V(0.3f, 0.3f, 0.28f), 0.3f, 0);
  const std::uint32_t asphalt = mat(SurfaceKind::kRoad, V(0.1f, 0.1f, 0.1f), 0.1f, rng.u32());
  // Brick (style 0 of 3) with windows: one material for every building.
  const std::uint32_t facade =
      mat(SurfaceKind::kFacade, V(0.45f, 0.17f, 0.1f), 0.35f, (rng.u32() / 3) * 3);
  const std::uint32_t lamp = mat(SurfaceKind::kPole, V(0.35f, 0.36f, 0.37f), 0.5f, 0);

  Vector2d lo = road.points().front(), hi = lo;
  for (const Vector2d& p : road.points())
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  // Untextured ground (constant texture coordinates): it looks the same under every bay.
  const Vector2d glo = lo - Vector2d::Constant(kGroundSkirt),
                 ghi = hi + Vector2d::Constant(kGroundSkirt);
  const Vector2f uv0 = Vector2f::Zero();
  scene.add_quad({glo.x(), glo.y(), 0}, {ghi.x(), glo.y(), 0}, {ghi.x(), ghi.y(), 0},
                 {glo.x(), ghi.y(), 0}, uv0, uv0, uv0, uv0, ground);
  add_bay_road(scene, road, hw, facade_bay_pitch(spec, road.length()), asphalt);

  // One building per bay and side where it fits: on the straights every bay, on the inside
  // of the bends none (they would overlap their neighbours or the road).
  const double bay = facade_bay_pitch(spec, road.length());
  Placer placer(road, hw);
  const auto bays = static_cast<int>(std::lround(road.length() / bay));
  for (const double side : {1.0, -1.0}) {
    for (int k = 0; k < bays; ++k) {
      const RoadCenterline::Sample c = road.at((k + 0.5) * bay);
      const Footprint f{c.point + side * c.left * (hw + spec.setback_m + 0.5 * spec.depth_m),
                        c.tangent, 0.5 * spec.width_m, 0.5 * spec.depth_m};
      // 5 cm of slack: the footprint's road-side edge lies exactly at the setback.
      if (!placer.try_occupy(f, hw + spec.setback_m - 0.05, 0.5)) continue;
      const double yaw = std::atan2(f.axis.y(), f.axis.x());
      scene.add_box({f.center.x(), f.center.y(), 0.0}, {spec.width_m, spec.depth_m, spec.height_m},
                    yaw, facade);
      const Vector2d post = c.point + side * c.left * (hw + spec.lamp_offset_m);
      scene.add_cylinder({post.x(), post.y(), 0.0}, {post.x(), post.y(), kLampHeight}, kLampRadius,
                         8, lamp);
    }
  }
  return scene;
}

}  // namespace campus
}  // namespace rmgs::sim
