// build_campus: ground, road with curbs, buildings, then furniture (campus_objects.cpp).
#include <algorithm>
#include <array>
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

constexpr float kCurbHeight = 0.12f;  // metres, a typical kerb
constexpr double kCurbWidth = 0.2;
constexpr double kGroundSkirt = 1000.0;  // metres of bare ground around the campus

std::array<Vector2d, 4> corners(const Footprint& f) {
  const Vector2d ex = f.axis * f.hx, ey = Vector2d(-f.axis.y(), f.axis.x()) * f.hy;
  return {f.center - ex - ey, f.center + ex - ey, f.center + ex + ey, f.center - ex + ey};
}

// Distance from a segment (in the footprint's local frame) to the box [-hx,hx]x[-hy,hy].
double segment_box_distance(const Vector2d& a, const Vector2d& b, double hx, double hy) {
  // Slab clipping: does the segment enter the box?
  double t0 = 0, t1 = 1;
  const Vector2d d = b - a;
  const double h[2] = {hx, hy};
  bool inside = true;
  for (int k = 0; k < 2 && inside; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      inside = std::abs(a[k]) <= h[k];
    } else {
      double ta = (-h[k] - a[k]) / d[k], tb = (h[k] - a[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      inside = t0 <= t1;
    }
  }
  if (inside) return 0.0;
  // Disjoint convex sets: the minimum is at a vertex of one of them.
  auto point_box = [&](const Vector2d& p) {
    return Vector2d(std::max(std::abs(p.x()) - hx, 0.0), std::max(std::abs(p.y()) - hy, 0.0))
        .norm();
  };
  double best = std::min(point_box(a), point_box(b));
  const double len2 = d.squaredNorm();
  for (const Vector2d& c :
       {Vector2d(-hx, -hy), Vector2d(hx, -hy), Vector2d(hx, hy), Vector2d(-hx, hy)}) {
    const double t = len2 > 0 ? std::clamp((c - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * d - c).norm());
  }
  return best;
}

}  // namespace

double distance_to_road(const Footprint& f, const RoadCenterline& road) {
  const auto& pts = road.points();
  const Vector2d ey(-f.axis.y(), f.axis.x());
  auto local = [&](const Vector2d& p) {
    const Vector2d q = p - f.center;
    return Vector2d(q.dot(f.axis), q.dot(ey));
  };
  double best = 1e300;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    best = std::min(
        best, segment_box_distance(local(pts[i]), local(pts[(i + 1) % pts.size()]), f.hx, f.hy));
  }
  return best;
}

bool overlaps(const Footprint& a, const Footprint& b, double margin) {
  // Separating axis test on the four edge normals; `a` inflated by margin.
  const auto ca = corners(a), cb = corners(b);
  const Vector2d axes[4] = {a.axis, {-a.axis.y(), a.axis.x()}, b.axis, {-b.axis.y(), b.axis.x()}};
  for (const Vector2d& n : axes) {
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (const Vector2d& p : ca)
      amin = std::min(amin, p.dot(n)), amax = std::max(amax, p.dot(n));
    for (const Vector2d& p : cb)
      bmin = std::min(bmin, p.dot(n)), bmax = std::max(bmax, p.dot(n));
    if (amax + margin < bmin || bmax + margin < amin) return false;
  }
  return true;
}

bool Placer::is_free(const Footprint& f, double clearance, double margin) const {
  for (const Footprint& o : occupied_) {
    if (overlaps(f, o, margin)) return false;
  }
  return distance_to_road(f, road_) >= clearance;
}

bool Placer::try_occupy(const Footprint& f, double clearance, double margin) {
  if (!is_free(f, clearance, margin)) return false;
  occupy(f);
  return true;
}

bool place_building(Scene& scene, Placer& placer, Rng& rng, const Palette& pal, const Footprint& f,
                    double clearance) {
  if (!placer.try_occupy(f, clearance, 2.0)) return false;
  const double yaw = std::atan2(f.axis.y(), f.axis.x());
  const double height = rng.uniform(6.0, 20.0);
  const std::uint32_t mat = pal.facades[rng.index(pal.facades.size())];
  scene.add_box({f.center.x(), f.center.y(), 0.0}, {2 * f.hx, 2 * f.hy, height}, yaw, mat);
  const Vector2d ey(-f.axis.y(), f.axis.x());
  if (rng.chance(0.4)) {  // a lower wing on one side, along the footprint's y axis
    const double side = rng.chance(0.5) ? 1.0 : -1.0;
    Footprint w{f.center, f.axis, f.hx * rng.uniform(0.4, 0.8), f.hy * rng.uniform(0.5, 1.0)};
    w.center += side * ey * (f.hy + w.hy) + f.axis * rng.uniform(-0.5, 0.5) * (f.hx - w.hx);
    if (placer.try_occupy(w, clearance, 2.0)) {
      scene.add_box({w.center.x(), w.center.y(), 0.0},
                    {2 * w.hx, 2 * w.hy, std::max(6.0, height * rng.uniform(0.4, 0.8))}, yaw, mat);
    }
  }
  const int units = static_cast<int>(rng.uniform(0.0, 3.0));
  for (int i = 0; i < units; ++i) {  // rooftop plant rooms / AC units
    const Vector2d sz(rng.uniform(1.5, 4.0), rng.uniform(1.5, 3.5));
    const Vector2d c = f.center + f.axis * rng.uniform(-1, 1) * std::max(0.0, f.hx - sz.x()) +
                       ey * rng.uniform(-1, 1) * std::max(0.0, f.hy - sz.y());
    scene.add_box({c.x(), c.y(), height}, {sz.x(), sz.y(), rng.uniform(1.0, 2.5)}, yaw,
                  pal.roof_unit);
  }
  return true;
}

namespace {

Palette make_palette(Scene& scene, Rng& rng, double half_width) {
  Palette p;
  auto mat = [&](SurfaceKind k, Eigen::Vector3f rgb, float refl, std::uint32_t style,
                 std::uint32_t styles) {
    Material m;
    m.kind = k;
    m.base_rgb = rgb;
    m.reflectivity = refl;
    m.pattern_seed = (rng.u32() / styles) * styles + style;
    m.road_half_width = static_cast<float>(half_width);
    return scene.add_material(m);
  };
  using V = Eigen::Vector3f;
  p.ground = mat(SurfaceKind::kGround, V(0.16f, 0.26f, 0.08f), 0.3f, 0, 1);
  p.road = mat(SurfaceKind::kRoad, V(0.1f, 0.1f, 0.1f), 0.1f, 0, 1);
  p.curb = mat(SurfaceKind::kClutter, V(0.5f, 0.49f, 0.46f), 0.45f, 0, 4);
  p.roof_unit = mat(SurfaceKind::kClutter, V(0.6f, 0.6f, 0.62f), 0.5f, 0, 4);
  const V facade_rgb[] = {V(0.45f, 0.17f, 0.1f), V(0.6f, 0.55f, 0.45f), V(0.5f, 0.5f, 0.5f),
                          V(0.72f, 0.7f, 0.65f), V(0.55f, 0.35f, 0.2f), V(0.35f, 0.4f, 0.45f),
                          V(0.62f, 0.45f, 0.3f), V(0.4f, 0.42f, 0.38f)};
  for (std::uint32_t i = 0; i < 8; ++i) {
    p.facades.push_back(mat(SurfaceKind::kFacade, facade_rgb[i], 0.3f + 0.05f * (i % 3), i % 3, 3));
  }
  p.poles.push_back(mat(SurfaceKind::kPole, V(0.35f, 0.36f, 0.37f), 0.5f, 0, 1));
  p.poles.push_back(mat(SurfaceKind::kPole, V(0.08f, 0.2f, 0.12f), 0.35f, 0, 1));
  p.sign = mat(SurfaceKind::kClutter, V(0.1f, 0.25f, 0.6f), 0.9f, 3, 4);
  p.wood = mat(SurfaceKind::kClutter, V(0.45f, 0.3f, 0.16f), 0.35f, 1, 4);
  p.bin = mat(SurfaceKind::kClutter, V(0.12f, 0.3f, 0.15f), 0.3f, 0, 4);
  p.box = mat(SurfaceKind::kClutter, V(0.55f, 0.42f, 0.28f), 0.4f, 0, 4);
  const V car_rgb[] = {V(0.6f, 0.05f, 0.05f), V(0.05f, 0.15f, 0.5f), V(0.8f, 0.8f, 0.8f),
                       V(0.05f, 0.05f, 0.05f), V(0.5f, 0.5f, 0.52f)};
  for (const V& c : car_rgb)
    p.cars.push_back(mat(SurfaceKind::kClutter, c, 0.5f, 2, 4));
  p.foliage.push_back(mat(SurfaceKind::kTree, V(0.1f, 0.25f, 0.06f), 0.45f, 0, 2));
  p.foliage.push_back(mat(SurfaceKind::kTree, V(0.06f, 0.18f, 0.08f), 0.4f, 0, 2));
  p.bark = mat(SurfaceKind::kTree, V(0.25f, 0.17f, 0.1f), 0.3f, 1, 2);
  return p;
}

// Offset of centreline vertex i by d metres to the left, mitred at the joints.
Vector2d offset_point(const RoadCenterline& road, std::size_t i, double d) {
  const auto& pts = road.points();
  const std::size_t n = pts.size();
  auto seg_left = [&](std::size_t k) {
    const Vector2d t = (pts[(k + 1) % n] - pts[k]).normalized();
    return Vector2d(-t.y(), t.x());
  };
  const Vector2d a = seg_left((i + n - 1) % n), b = seg_left(i);
  const Vector2d m = (a + b).normalized();
  return pts[i] + m * (d / std::max(m.dot(b), 0.5));
}

// No kerbs in `flush`: the road runs level with the ground there.
void add_road(Scene& scene, const RoadCenterline& road, double hw, const Palette& pal,
              const std::vector<Footprint>& flush, const RoadSection& section) {
  const auto& pts = road.points();
  const auto& cum = road.cumulative();
  const std::size_t n = pts.size();
  // Stretch u slightly so the 6 m dash period closes seamlessly around the loop.
  const double periods = std::max(1.0, std::round(road.length() / 6.0));
  const double k = periods * 6.0 / road.length();
  const double zr = kRoadSurfaceHeight, zc = section.kerb_top_m, kerb_width = section.kerb_width_m;
  auto at = [](const Vector2d& p, double z) { return Vector3d(p.x(), p.y(), z); };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    const float ui = static_cast<float>(cum[i] * k), uj = static_cast<float>(cum[i + 1] * k);
    for (int strip = 0; strip < section.strips; ++strip) {  // one strip: exactly ±hw
      const double w0 = hw * (2.0 * strip / section.strips - 1);
      const double w1 = hw * (2.0 * (strip + 1) / section.strips - 1);
      const float f0 = static_cast<float>(w0), f1 = static_cast<float>(w1);
      scene.add_quad(at(offset_point(road, i, w0), zr), at(offset_point(road, j, w0), zr),
                     at(offset_point(road, j, w1), zr), at(offset_point(road, i, w1), zr), {ui, f0},
                     {uj, f0}, {uj, f1}, {ui, f1}, pal.road);
    }
    for (const double side : {1.0, -1.0}) {
      // Vertex order flips with the side so every face is counter-clockwise from outside.
      const std::size_t a = side > 0 ? i : j, b = side > 0 ? j : i;
      const float ua = side > 0 ? ui : uj, ub = side > 0 ? uj : ui;
      const Vector2d ea = offset_point(road, a, side * hw), eb = offset_point(road, b, side * hw);
      const Vector2d oa = offset_point(road, a, side * (hw + kerb_width));
      const Vector2d ob = offset_point(road, b, side * (hw + kerb_width));
      // On the inside of a bend tighter than the kerb offset the mitred offsets fold back
      // over the road: drop those kerb pieces rather than put a kerb on the carriageway.
      bool folded = false;
      bool level = false;
      for (const Vector2d& q : {ea, eb, oa, ob}) {
        folded |= road.distance(q) < hw - 1e-3;
        for (const Footprint& f : flush)
          level |= contains(f, q);
      }
      if (folded || level) continue;
      const float fz = static_cast<float>(zc), fr = static_cast<float>(zr);
      const float w0 = static_cast<float>(side * hw),
                  w1 = static_cast<float>(side * (hw + kerb_width));
      scene.add_quad(at(ea, zr), at(eb, zr), at(eb, zc), at(ea, zc), {ua, fr}, {ub, fr}, {ub, fz},
                     {ua, fz}, pal.curb);
      scene.add_quad(at(ea, zc), at(eb, zc), at(ob, zc), at(oa, zc), {ua, w0}, {ub, w0}, {ub, w1},
                     {ua, w1}, pal.curb);
      scene.add_quad(at(ob, 0), at(oa, 0), at(oa, zc), at(ob, zc), {ub, 0}, {ua, 0}, {ua, fz},
                     {ub, fz}, pal.curb);
    }
  }
}

// Rows of buildings facing the road on both sides, set back by at least `setback`.
void add_roadside_buildings(Scene& scene, Placer& placer, Rng& rng, const Palette& pal,
                            double setback) {
  const RoadCenterline& road = placer.road();
  const double hw = placer.half_width();
  for (const double side : {1.0, -1.0}) {
    double s = rng.uniform(0.0, 15.0);
    const double end = s + road.length();
    while (s < end) {
      double w = rng.uniform(12.0, 36.0), d = rng.uniform(10.0, 24.0);
      const double back = setback + rng.uniform(0.0, 8.0);
      double placed_width = 0;
      // Shrink on failure: on bends and in small courtyards only smaller blocks fit.
      for (int attempt = 0; attempt < 4 && placed_width == 0; ++attempt) {
        const auto c = road.at(s + 0.5 * w);
        const Footprint f{c.point + side * c.left * (hw + back + 0.5 * d), c.tangent, 0.5 * w,
                          0.5 * d};
        if (place_building(scene, placer, rng, pal, f, hw + setback)) placed_width = w;
        w *= 0.7;
        d *= 0.8;
      }
      s += placed_width > 0 ? placed_width + rng.uniform(3.0, 15.0) : 4.0;
    }
  }
}

// Shears every vertex along z by the ground plane: a plane maps to a plane, so the faces
// stay flat and joined, and vertical faces stay vertical.
void tilt(Scene& scene, const Eigen::Vector2d& slope) {
  if (slope.isZero()) return;  // the level campus, bit for bit
  for (Eigen::Vector3f& v : scene.vertices)
    v.z() += static_cast<float>(slope.x() * v.x() + slope.y() * v.y());
}

}  // namespace
}  // namespace campus

Scene build_campus(const CampusLayout& layout) {
  using namespace campus;
  if (!(layout.road_half_width > 0)) throw std::invalid_argument("road_half_width must be > 0");
  if (layout.building_setback < 0 || layout.extent_margin < 0) {
    throw std::invalid_argument("building_setback and extent_margin must be >= 0");
  }
  if (!(layout.ground_slope.cwiseAbs().maxCoeff() <= 0.15))
    throw std::invalid_argument("ground_slope must be within [-0.15, 0.15] per axis");
  if (layout.terrain && (!layout.corridors.empty() || layout.facade_street.bay_m > 0 ||
                         !layout.ground_slope.isZero()))
    throw std::invalid_argument("terrain: not with corridors, the facade street or a slope");
  if (layout.facade_street.bay_m > 0) {
    Scene street = build_facade_street(layout);
    tilt(street, layout.ground_slope);
    return street;
  }
  const RoadCenterline road(layout.road_centerline);
  Scene scene;
  scene.layout = layout;
  Rng rng(layout.seed);
  const double hw = layout.road_half_width;
  const Palette pal = make_palette(scene, rng, hw);

  Vector2d lo = road.points().front(), hi = lo;
  for (const Vector2d& p : road.points())
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo -= Vector2d::Constant(layout.extent_margin + hw);
  hi += Vector2d::Constant(layout.extent_margin + hw);
  // The ground plane runs far past the populated area so the camera sees a horizon, not
  // the edge of the world; objects are only placed within [lo, hi].
  const Vector2d glo = lo - Vector2d::Constant(kGroundSkirt),
                 ghi = hi + Vector2d::Constant(kGroundSkirt);
  RoadSection section{kCurbHeight, kCurbWidth, 1};
  if (layout.terrain) {
    add_terrain_ground(scene, road, hw, *layout.terrain, lo, hi, glo, ghi, pal.ground);
    section = terrain_road_section(*layout.terrain, hw, section);
  } else {
    scene.add_quad({glo.x(), glo.y(), 0}, {ghi.x(), glo.y(), 0}, {ghi.x(), ghi.y(), 0},
                   {glo.x(), ghi.y(), 0}, glo.cast<float>(), Vector2f(ghi.x(), glo.y()),
                   ghi.cast<float>(), Vector2f(glo.x(), ghi.y()), pal.ground);
  }
  // Around corridors the road has no kerbs: from inside, the LiDAR sees no vertical face
  // through the far opening.
  add_road(scene, road, hw, pal, corridor_keep_clear(layout), section);
  if (layout.terrain) add_speed_bumps(scene, *layout.terrain, hw);
  const std::size_t first_object_vertex = scene.vertices.size();

  Placer placer(road, hw);
  add_corridors(scene, placer, layout);  // before anything else is placed: they keep off it
  // Buildings first: their 2 m mutual spacing must not be blocked by kerbside furniture.
  add_roadside_buildings(scene, placer, rng, pal, layout.building_setback);
  add_street_lamps(scene, placer, rng, pal);
  add_signs(scene, placer, rng, pal);
  add_fences(scene, placer, rng, pal);
  add_roadside_clutter(scene, placer, rng, pal);
  add_roadside_trees(scene, placer, rng, pal);
  scatter_open_areas(scene, placer, rng, pal, lo, hi);
  tilt(scene, layout.ground_slope);
  if (layout.terrain)
    settle_on_terrain(scene, first_object_vertex, *layout.terrain, placer.occupied());
  return scene;
}

}  // namespace rmgs::sim
