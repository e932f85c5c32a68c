// Corridors: two wall slabs, a ceiling slab and a floor, all flat, with interior textures.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "sim/campus_placement.hpp"
#include "sim/interior_texture.hpp"

namespace rmgs::sim::campus {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// The floor lies this far above the ground, over the road surface (kRoadSurfaceHeight).
constexpr double kFloorHeight = 0.05;
constexpr double kClearViewStep = 5.0;  // metres per clear-view footprint

struct CorridorMaterials {
  std::uint32_t wall = 0, floor = 0, ceiling = 0;
};

CorridorMaterials add_materials(Scene& scene, Rng& rng) {
  auto mat = [&](Eigen::Vector3f rgb, float refl, std::uint32_t style) {
    Material m;
    m.kind = SurfaceKind::kInterior;
    m.base_rgb = rgb;
    m.reflectivity = refl;
    m.pattern_seed = (rng.u32() / 3) * 3 + style;
    return scene.add_material(m);
  };
  CorridorMaterials out;
  out.wall = mat({0.78f, 0.72f, 0.6f}, 0.55f, kInteriorWall);
  out.floor = mat({0.75f, 0.68f, 0.55f}, 0.35f, kInteriorFloor);
  out.ceiling = mat({0.85f, 0.85f, 0.82f}, 0.6f, kInteriorCeiling);
  return out;
}

void validate(const CorridorSpec& c) {
  if (!((c.end - c.start).norm() > 1.0) || !(c.width > 0.5) || !(c.height > 1.0) ||
      !(c.wall_thickness > 0) || !(c.clear_view_m >= 0)) {
    throw std::invalid_argument(
        "corridor: needs length > 1 m, width > 0.5 m, height > 1 m, wall thickness > 0 and "
        "clear_view_m >= 0");
  }
}

void add_corridor(Scene& scene, const CorridorSpec& c, const CorridorMaterials& mats) {
  validate(c);
  const Vector2d axis = (c.end - c.start).normalized(), left(-axis.y(), axis.x());
  const double length = (c.end - c.start).norm(), yaw = std::atan2(axis.y(), axis.x());
  const Vector2d mid = 0.5 * (c.start + c.end);
  const double hw = 0.5 * c.width, t = c.wall_thickness;
  for (const double side : {1.0, -1.0}) {
    const Vector2d centre = mid + side * left * (hw + 0.5 * t);
    scene.add_box({centre.x(), centre.y(), 0.0}, {length, t, c.height}, yaw, mats.wall);
  }
  scene.add_box({mid.x(), mid.y(), c.height}, {length, c.width + 2 * t, t}, yaw, mats.ceiling);
  const auto at = [](const Vector2d& p) { return Vector3d(p.x(), p.y(), kFloorHeight); };
  const Vector2d f[4] = {c.start - left * hw, c.end - left * hw, c.end + left * hw,
                         c.start + left * hw};
  scene.add_quad(at(f[0]), at(f[1]), at(f[2]), at(f[3]), f[0].cast<float>(), f[1].cast<float>(),
                 f[2].cast<float>(), f[3].cast<float>(), mats.floor);
}

}  // namespace

std::vector<Footprint> corridor_keep_clear(const CampusLayout& layout) {
  std::vector<Footprint> out;
  for (const CorridorSpec& c : layout.corridors) {
    validate(c);
    const Vector2d axis = (c.end - c.start).normalized();
    const double length = (c.end - c.start).norm(), hw = 0.5 * c.width;
    out.push_back({0.5 * (c.start + c.end), axis, 0.5 * length, hw + c.wall_thickness});
    // Beyond each end: what a sensor half-way along the axis sees through the opening, the
    // lateral reach growing linearly with the distance, plus a metre.
    for (double x = 0; x < c.clear_view_m; x += kClearViewStep) {
      const double x1 = std::min(c.clear_view_m, x + kClearViewStep);
      const double reach = hw * (0.5 * length + x1) / (0.5 * length) + 1.0;
      out.push_back({c.end + axis * (0.5 * (x + x1)), axis, 0.5 * (x1 - x), reach});
      out.push_back({c.start - axis * (0.5 * (x + x1)), axis, 0.5 * (x1 - x), reach});
    }
  }
  return out;
}

bool contains(const Footprint& f, const Vector2d& p) {
  const Vector2d q = p - f.center;
  return std::abs(q.dot(f.axis)) <= f.hx &&
         std::abs(q.x() * f.axis.y() - q.y() * f.axis.x()) <= f.hy;
}

void add_corridors(Scene& scene, Placer& placer, const CampusLayout& layout) {
  if (layout.corridors.empty()) return;
  for (const Footprint& f : corridor_keep_clear(layout))
    placer.occupy(f);
  // Its own random stream: the campus's other random draws stay those of the layout
  // without corridors.
  Rng rng(layout.seed ^ 0xC0221D0Full);
  const CorridorMaterials mats = add_materials(scene, rng);
  for (const CorridorSpec& c : layout.corridors)
    add_corridor(scene, c, mats);
}

}  // namespace rmgs::sim::campus
