// Campus furniture: street lamps, signs, fences, benches, bins, boxes, cars and trees.
// Thin structures (poles, rails, posts) have radii 0.05-0.15 m, a LiDAR/edge stress test.
#include <cmath>

#include "sim/campus_placement.hpp"

namespace rmgs::sim::campus {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

Vector3d at(const Vector2d& p, double z) {
  return {p.x(), p.y(), z};
}
double heading(const Vector2d& v) {
  return std::atan2(v.y(), v.x());
}
Vector2d unit(double yaw) {
  return {std::cos(yaw), std::sin(yaw)};
}

void add_bench(Scene& scene, const Palette& pal, const Vector2d& pos, const Vector2d& along,
               const Vector2d& back) {
  const double yaw = heading(along);
  scene.add_box(at(pos, 0.42), {1.6, 0.45, 0.06}, yaw, pal.wood);
  for (const double s : {-0.7, 0.7}) {
    scene.add_box(at(pos + s * along, 0.0), {0.06, 0.45, 0.42}, yaw, pal.bin);
  }
  scene.add_box(at(pos + 0.22 * back, 0.5), {1.6, 0.05, 0.4}, yaw, pal.wood);
}

}  // namespace

void add_street_lamps(Scene& scene, Placer& placer, Rng& rng, const Palette& pal) {
  const double hw = placer.half_width();
  const double len = placer.road().length();
  for (const double side : {1.0, -1.0}) {
    for (double s = rng.uniform(0.0, 20.0); s < len; s += rng.uniform(22.0, 30.0)) {
      const auto c = placer.road().at(s);
      const Vector2d out = side * c.left;  // away from the road
      const Vector2d pos = c.point + out * (hw + 0.9);
      // Pole, an arm reaching 0.6 m towards the road, and the lamp head: all beyond hw+0.15.
      const Footprint f{c.point + out * (hw + 0.6), c.tangent, 0.35, 0.42};
      if (!placer.try_occupy(f, hw + 0.15, 0.2)) continue;
      const std::uint32_t mat = pal.poles[rng.index(pal.poles.size())];
      const double h = rng.uniform(6.0, 8.0);
      scene.add_cylinder(at(pos, 0), at(pos, h), rng.uniform(0.08, 0.12), 8, mat);
      scene.add_cylinder(at(pos, h - 0.2), at(pos - out * 0.55, h - 0.2), 0.05, 6, mat);
      scene.add_box(at(pos - out * 0.6, h - 0.35), {0.6, 0.3, 0.15}, heading(c.tangent), mat);
    }
  }
}

void add_signs(Scene& scene, Placer& placer, Rng& rng, const Palette& pal) {
  const double hw = placer.half_width();
  for (double s = rng.uniform(5.0, 40.0); s < placer.road().length();
       s += rng.uniform(35.0, 70.0)) {
    const auto c = placer.road().at(s);
    const Vector2d pos = c.point + (rng.chance(0.5) ? 1.0 : -1.0) * c.left * (hw + 0.55);
    if (!placer.try_occupy({pos, c.tangent, 0.4, 0.15}, hw + 0.3, 0.2)) continue;
    scene.add_cylinder(at(pos, 0), at(pos, 2.0), 0.05, 6, pal.poles[0]);
    scene.add_box(at(pos, 2.0), {0.7, 0.04, 0.55}, heading(c.tangent), pal.sign);
  }
}

void add_fences(Scene& scene, Placer& placer, Rng& rng, const Palette& pal) {
  const double hw = placer.half_width();
  const double block = 24.0, spacing = 2.0;
  for (const double side : {1.0, -1.0}) {
    for (double s0 = 0; s0 + block <= placer.road().length(); s0 += block) {
      if (!rng.chance(0.35)) continue;
      const std::uint32_t mat = pal.poles[rng.index(pal.poles.size())];
      const double d = hw + rng.uniform(1.6, 2.2);
      Vector2d prev = Vector2d::Zero();
      bool have_prev = false, prev_post = false;
      for (double s = s0; s <= s0 + block + 1e-9; s += spacing) {
        const auto c = placer.road().at(s);
        const Vector2d p = c.point + side * c.left * d;
        if (have_prev) {
          const Vector2d v = p - prev;
          const double l = v.norm();
          // Shortened by 0.1 m at each end so consecutive sections do not overlap.
          const Footprint f{0.5 * (p + prev), v / l, 0.5 * l - 0.1, 0.08};
          if (l > 0.3 && placer.try_occupy(f, hw + 1.0, 0.05)) {
            if (!prev_post) scene.add_cylinder(at(prev, 0), at(prev, 1.1), 0.05, 6, mat);
            scene.add_cylinder(at(p, 0), at(p, 1.1), 0.05, 6, mat);
            for (const double z : {0.5, 1.0}) {
              scene.add_cylinder(at(prev, z), at(p, z), 0.05, 6, mat);
            }
            prev_post = true;
          } else {
            prev_post = false;
          }
        }
        prev = p;
        have_prev = true;
      }
    }
  }
}

bool place_car(Scene& scene, Placer& placer, Rng& rng, const Palette& pal, const Vector2d& pos,
               double yaw, double clearance) {
  const Vector2d ax = unit(yaw), ay(-ax.y(), ax.x());
  if (!placer.try_occupy({pos, ax, 2.45, 0.97}, clearance, 0.3)) return false;
  const std::uint32_t mat = pal.cars[rng.index(pal.cars.size())];
  const double len = rng.uniform(4.0, 4.8), wid = rng.uniform(1.7, 1.9);
  // Body on the wheels, cabin on the body (the car texture darkens 0.95-1.4 m: windows).
  const double body = rng.uniform(0.65, 0.8);
  scene.add_box(at(pos, 0.2), {len, wid, body}, yaw, mat);
  scene.add_box(at(pos - ax * 0.2, 0.2 + body), {0.55 * len, 0.9 * wid, 0.5}, yaw, mat);
  for (const double sx : {-0.32, 0.32}) {
    for (const double sy : {-1.0, 1.0}) {
      const Vector2d w = pos + ax * sx * len + ay * sy * 0.5 * wid;
      scene.add_cylinder(at(w - ay * sy * 0.11, 0.32), at(w + ay * sy * 0.02, 0.32), 0.32, 10,
                         pal.cars[3]);
    }
  }
  return true;
}

bool place_tree(Scene& scene, Placer& placer, Rng& rng, const Palette& pal, const Vector2d& pos,
                double clearance, double max_radius) {
  const bool conifer = rng.chance(0.5);
  const double r = std::min(max_radius, conifer ? rng.uniform(1.2, 2.2) : rng.uniform(1.3, 2.3));
  if (r < 0.8) return false;
  if (!placer.try_occupy({pos, {1, 0}, r, r}, clearance, 0.3)) return false;
  const std::uint32_t mat = pal.foliage[rng.index(pal.foliage.size())];
  const double trunk_r = rng.uniform(0.1, 0.15);
  if (conifer) {
    const double ht = rng.uniform(1.0, 2.0);
    scene.add_cylinder(at(pos, 0), at(pos, ht + 0.5), trunk_r, 8, pal.bark);
    scene.add_cone(at(pos, 0.8 * ht), r, rng.uniform(3.5, 7.0), 8, mat);
  } else {
    const double ht = rng.uniform(2.0, 3.5), s = 2.0 * r / std::sqrt(2.0);
    const double yaw = rng.uniform(0.0, kPi);
    scene.add_cylinder(at(pos, 0), at(pos, ht + 0.3), trunk_r, 8, pal.bark);
    const double sz = rng.uniform(2.0, 4.0);
    scene.add_box(at(pos, ht - 0.2), {s, s, sz}, yaw, mat);
    scene.add_box(at(pos, ht), {s, s, sz - 0.4}, yaw + 0.25 * kPi, mat);
  }
  return true;
}

void add_roadside_clutter(Scene& scene, Placer& placer, Rng& rng, const Palette& pal) {
  const double hw = placer.half_width();
  for (const double side : {1.0, -1.0}) {
    for (double s = rng.uniform(0.0, 10.0); s < placer.road().length();
         s += rng.uniform(6.0, 14.0)) {
      const auto c = placer.road().at(s);
      const Vector2d out = side * c.left;
      const double pick = rng.uniform();
      if (pick < 0.25) {  // parked car along the kerb
        place_car(scene, placer, rng, pal, c.point + out * (hw + 1.35), heading(c.tangent),
                  hw + 0.3);
        continue;
      }
      const Vector2d pos = c.point + out * (hw + rng.uniform(0.9, 2.6));
      if (pick < 0.5) {
        if (placer.try_occupy({pos, c.tangent, 0.85, 0.3}, hw + 0.5, 0.2)) {
          add_bench(scene, pal, pos, c.tangent, out);
        }
      } else if (pick < 0.75) {
        if (placer.try_occupy({pos, c.tangent, 0.3, 0.3}, hw + 0.5, 0.2)) {
          scene.add_cylinder(at(pos, 0), at(pos, 0.9), 0.28, 10, pal.bin);
        }
      } else {
        const double yaw = rng.uniform(0.0, kPi);
        if (placer.try_occupy({pos, unit(yaw), 0.7, 0.7}, hw + 0.5, 0.2)) {
          const double a = rng.uniform(0.4, 1.0), b = rng.uniform(0.3, 0.8);
          scene.add_box(at(pos, 0), {a, a, a}, yaw, pal.box);
          if (rng.chance(0.5)) scene.add_box(at(pos, a), {b, b, b}, yaw + 0.3, pal.box);
        }
      }
    }
  }
}

void add_roadside_trees(Scene& scene, Placer& placer, Rng& rng, const Palette& pal) {
  const double hw = placer.half_width();
  for (const double side : {1.0, -1.0}) {
    for (double s = rng.uniform(0.0, 10.0); s < placer.road().length();
         s += rng.uniform(8.0, 20.0)) {
      const auto c = placer.road().at(s);
      const double d = rng.uniform(2.6, 7.0);
      // Foliage must not overhang the road: radius at most d - 0.5.
      place_tree(scene, placer, rng, pal, c.point + side * c.left * (hw + d), hw + 0.4, d - 0.5);
    }
  }
}

void scatter_open_areas(Scene& scene, Placer& placer, Rng& rng, const Palette& pal,
                        const Vector2d& lo, const Vector2d& hi) {
  const double hw = placer.half_width();
  auto random_point = [&](double inset) {
    return Vector2d(rng.uniform(lo.x() + inset, hi.x() - inset),
                    rng.uniform(lo.y() + inset, hi.y() - inset));
  };
  for (int i = 0; i < 150; ++i) {
    const Vector2d c = random_point(15.0);
    const Footprint f{c, unit(rng.uniform(0.0, kPi)), rng.uniform(6.0, 18.0),
                      rng.uniform(5.0, 12.0)};
    place_building(scene, placer, rng, pal, f, hw + 12.0);
  }
  for (int lot = 0; lot < 6; ++lot) {  // parking lots: rows of cars
    const Vector2d c = random_point(20.0);
    const double yaw = rng.uniform(0.0, kPi);
    const Vector2d ax = unit(yaw), ay(-ax.y(), ax.x());
    for (int row = 0; row < 2; ++row) {
      for (int k = 0; k < 6; ++k) {
        if (!rng.chance(0.75)) continue;
        const Vector2d p = c + ay * (k * 2.7) + ax * (row * 6.0);
        place_car(scene, placer, rng, pal, p, yaw + (row ? kPi : 0.0), hw + 6.0);
      }
    }
  }
  for (int i = 0; i < 500; ++i) {
    place_tree(scene, placer, rng, pal, random_point(2.0), hw + 3.0, 2.5);
  }
  for (int i = 0; i < 80; ++i) {
    const Vector2d p = random_point(5.0);
    const double yaw = rng.uniform(0.0, kPi), a = rng.uniform(0.5, 2.0);
    if (placer.try_occupy({p, unit(yaw), 0.5 * a, 0.5 * a}, hw + 3.0, 0.3)) {
      scene.add_box(at(p, 0), {a, a, a * rng.uniform(0.5, 1.5)}, yaw, pal.box);
    }
  }
}

}  // namespace rmgs::sim::campus
