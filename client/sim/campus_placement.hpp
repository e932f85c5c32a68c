// Internal to build_campus: a portable seeded PRNG, 2-D footprints and the placement
// bookkeeping that keeps objects off the road corridor and off each other.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "sim/scene.hpp"

namespace rmgs::sim::campus {

// Uniforms computed from raw mt19937_64 output: std:: distributions differ between
// standard libraries, and the campus must be identical everywhere for a given seed.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  bool chance(double p) { return uniform() < p; }
  std::size_t index(std::size_t n) {
    return std::min(n - 1, static_cast<std::size_t>(uniform() * static_cast<double>(n)));
  }
  std::uint32_t u32() { return static_cast<std::uint32_t>(gen_() >> 32); }

 private:
  std::mt19937_64 gen_;
};

// An oriented rectangle in the (x, y) plane.
struct Footprint {
  Eigen::Vector2d center;
  Eigen::Vector2d axis;  // unit, along the half-extent hx
  double hx = 0, hy = 0;
};

// Materials of the campus, by role.
struct Palette {
  std::uint32_t ground = 0, road = 0, curb = 0, roof_unit = 0;
  std::vector<std::uint32_t> facades, poles, cars, foliage;
  std::uint32_t sign = 0, wood = 0, bin = 0, box = 0, bark = 0;
};

class Placer {
 public:
  Placer(const RoadCenterline& road, double half_width) : road_(road), half_width_(half_width) {}

  // True if f keeps `clearance` (metres, from the centreline) off the road and `margin`
  // off every occupied footprint.
  bool is_free(const Footprint& f, double clearance, double margin) const;
  void occupy(const Footprint& f) { occupied_.push_back(f); }
  // Both checks, then occupies; returns whether f was free.
  bool try_occupy(const Footprint& f, double clearance, double margin);

  const RoadCenterline& road() const { return road_; }
  double half_width() const { return half_width_; }
  // Every footprint occupied so far, in order.
  const std::vector<Footprint>& occupied() const { return occupied_; }

 private:
  const RoadCenterline& road_;
  double half_width_;
  std::vector<Footprint> occupied_;
};

double distance_to_road(const Footprint& f, const RoadCenterline& road);
bool overlaps(const Footprint& a, const Footprint& b, double margin);

// The layout's corridors (campus_corridor.cpp): their geometry and materials, with
// corridor_keep_clear occupied in the placer.
void add_corridors(Scene& scene, Placer& placer, const CampusLayout& layout);
// The ground the corridors keep clear of objects and kerbs: each corridor's footprint and
// its clear-view zones beyond the ends. Throws std::invalid_argument on a bad corridor.
std::vector<Footprint> corridor_keep_clear(const CampusLayout& layout);
bool contains(const Footprint& f, const Eigen::Vector2d& p);

// Roadside furniture and vegetation (campus_objects.cpp).
void add_street_lamps(Scene& scene, Placer& placer, Rng& rng, const Palette& pal);
void add_signs(Scene& scene, Placer& placer, Rng& rng, const Palette& pal);
void add_fences(Scene& scene, Placer& placer, Rng& rng, const Palette& pal);
void add_roadside_clutter(Scene& scene, Placer& placer, Rng& rng, const Palette& pal);
void add_roadside_trees(Scene& scene, Placer& placer, Rng& rng, const Palette& pal);
// Random objects over the ground rectangle [lo, hi], away from the road.
void scatter_open_areas(Scene& scene, Placer& placer, Rng& rng, const Palette& pal,
                        const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);

// The road's cross-section: the kerb on each side (its top this high above the ground,
// this wide) and how many strips the carriageway is split into across it (one when flat;
// narrower strips follow the hills).
struct RoadSection {
  double kerb_top_m = 0;
  double kerb_width_m = 0;
  int strips = 1;
};

// Non-flat ground (campus_terrain.cpp, terrain.hpp). The section of a road on `terrain`:
// the flat one, with a pavement for a kerb when the terrain has kerbs and 1 m strips when
// it has hills.
RoadSection terrain_road_section(const Terrain& terrain, double half_width,
                                 const RoadSection& flat);
// The ground, in place of the flat quad over [glo, ghi]: a grid of kTerrainCell cells over
// the populated rectangle [lo, hi], growing outside it; with kerbs, raised to the pavement
// wherever a cell is clear of the road.
void add_terrain_ground(Scene& scene, const RoadCenterline& road, double half_width,
                        const Terrain& terrain, const Eigen::Vector2d& lo,
                        const Eigen::Vector2d& hi, const Eigen::Vector2d& glo,
                        const Eigen::Vector2d& ghi, std::uint32_t material);
// The terrain's speed humps across the carriageway (with a material of their own).
void add_speed_bumps(Scene& scene, const Terrain& terrain, double half_width);
// Lifts the objects (vertices from `first_object_vertex` on) onto the pavement level and
// sinks their bases into the ground; moves each object standing in one of the `placed`
// footprints rigidly up by the lowest hill under that footprint (a building stays a box),
// and every other vertex up by the hills under it.
void settle_on_terrain(Scene& scene, std::size_t first_object_vertex, const Terrain& terrain,
                       const std::vector<Footprint>& placed);

// The street of identical facades (facade_street.cpp), for layout.facade_street.bay_m > 0.
Scene build_facade_street(const CampusLayout& layout);

// Single objects; `pos` is the foot point, `yaw` the heading of the object's x axis.
bool place_car(Scene& scene, Placer& placer, Rng& rng, const Palette& pal,
               const Eigen::Vector2d& pos, double yaw, double clearance);
bool place_tree(Scene& scene, Placer& placer, Rng& rng, const Palette& pal,
                const Eigen::Vector2d& pos, double clearance, double max_radius);
bool place_building(Scene& scene, Placer& placer, Rng& rng, const Palette& pal, const Footprint& f,
                    double clearance);

}  // namespace rmgs::sim::campus
