// The campus on non-flat ground (terrain.hpp): the ground grid, the raised pavement, the
// speed humps and the objects moved onto the hills. The campus is built flat, then the
// ground and the road are moved up by the hills under each vertex (the grid and the road
// strips are fine enough that the faces between vertices stay within millimetres of the
// height field), and each object rigidly by the lowest hill under its footprint.
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "sim/campus_placement.hpp"
#include "sim/terrain.hpp"

namespace rmgs::sim::campus {

using Eigen::Vector2d;
using Eigen::Vector2f;
using Eigen::Vector3d;

namespace {

// Ground cells over the populated area: with grades of ~10 % changing over ~100 m the
// height field bends by at most ~4 mm across a cell's diagonal, well under the road's 2 cm.
constexpr double kTerrainCell = 2.0;      // m
constexpr double kCellGrowth = 1.25;      // outside the populated area, per cell
constexpr double kRoadStripWidth = 1.0;   // m: the carriageway's strips across it
constexpr double kRoadClearance = 0.1;    // m: raised cells keep this far off the road edge
constexpr double kPavementInset = 0.005;  // m: raised ground below the pavement (no z-fight)
// Objects' bases go this far into the ground below the lowest hill under them: the ground
// may dip a little between the points the lowest is taken at.
constexpr double kFoundationDepth = 1.0;  // m
// A hump's surface: this many rows along it (0.23 m: within 1 mm of the profile), this
// far over the road surface it covers.
constexpr int kBumpRows = 16;
constexpr double kBumpLift = 0.001;  // m

// Grid coordinates from glo to ghi: cells of about kTerrainCell inside [lo, hi], then
// growing by kCellGrowth per cell out to the ends.
std::vector<double> grid_lines(double glo, double lo, double hi, double ghi) {
  const int n = std::max(1, static_cast<int>(std::ceil((hi - lo) / kTerrainCell)));
  const double step = (hi - lo) / n;
  std::vector<double> below, out;
  for (double x = lo, s = step; x > glo;) {
    s *= kCellGrowth;
    x = std::max(glo, x - s);
    below.push_back(x);
  }
  out.assign(below.rbegin(), below.rend());
  for (int i = 0; i <= n; ++i)
    out.push_back(lo + step * i);
  for (double x = hi, s = step; x < ghi;) {
    s *= kCellGrowth;
    x = std::min(ghi, x + s);
    out.push_back(x);
  }
  return out;
}

// Height of the raised ground off the road, above the flat ground plane.
double raised_ground_z(const Terrain& terrain) {
  return terrain.has_kerbs() ? terrain.pavement_height() - kPavementInset : 0.0;
}

}  // namespace

RoadSection terrain_road_section(const Terrain& terrain, double half_width,
                                 const RoadSection& flat) {
  RoadSection s = flat;
  if (terrain.has_kerbs()) {
    s.kerb_top_m = terrain.pavement_height();
    s.kerb_width_m = kPavementWidth;
  }
  if (terrain.has_hills())
    s.strips = std::max(1, static_cast<int>(std::ceil(2 * half_width / kRoadStripWidth)));
  return s;
}

void add_terrain_ground(Scene& scene, const RoadCenterline& road, double half_width,
                        const Terrain& terrain, const Vector2d& lo, const Vector2d& hi,
                        const Vector2d& glo, const Vector2d& ghi, std::uint32_t material) {
  const std::vector<double> xs = grid_lines(glo.x(), lo.x(), hi.x(), ghi.x());
  const std::vector<double> ys = grid_lines(glo.y(), lo.y(), hi.y(), ghi.y());
  const std::size_t nx = xs.size(), ny = ys.size();
  // Which grid points are clear of the road (only with kerbs: else all ground is level).
  std::vector<char> clear(nx * ny, 1);
  if (terrain.has_kerbs()) {
    Vector2d rlo = road.points().front(), rhi = rlo;
    for (const Vector2d& p : road.points())
      rlo = rlo.cwiseMin(p), rhi = rhi.cwiseMax(p);
    const double reach = half_width + kRoadClearance;
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        const Vector2d p(xs[i], ys[j]);
        const bool far =
            (p.array() < rlo.array() - reach).any() || (p.array() > rhi.array() + reach).any();
        clear[j * nx + i] = far || road.distance(p) >= reach;
      }
  }
  const double raised = raised_ground_z(terrain);
  for (std::size_t j = 0; j + 1 < ny; ++j)
    for (std::size_t i = 0; i + 1 < nx; ++i) {
      const std::size_t k = j * nx + i;
      // A cell clear of the road at all four corners is pavement level; the others stay at
      // the ground plane, under the road and the pavement strips.
      const bool up =
          terrain.has_kerbs() && clear[k] && clear[k + 1] && clear[k + nx] && clear[k + nx + 1];
      const double z = up ? raised : 0.0;
      const Vector3d a(xs[i], ys[j], z), b(xs[i + 1], ys[j], z), c(xs[i + 1], ys[j + 1], z),
          d(xs[i], ys[j + 1], z);
      scene.add_quad(a, b, c, d, a.head<2>().cast<float>(), b.head<2>().cast<float>(),
                     c.head<2>().cast<float>(), d.head<2>().cast<float>(), material);
    }
}

void add_speed_bumps(Scene& scene, const Terrain& terrain, double half_width) {
  if (!terrain.has_bumps()) return;
  Material m;  // asphalt with the road's markings, a shade lighter (patched)
  m.kind = SurfaceKind::kRoad;
  m.base_rgb = Eigen::Vector3f(0.16f, 0.16f, 0.15f);
  m.reflectivity = 0.15f;
  m.road_half_width = static_cast<float>(half_width);
  const std::uint32_t material = scene.add_material(m);
  const LoopCurve& road = *terrain.road_curve();
  const int strips = std::max(1, static_cast<int>(std::ceil(2 * half_width / kRoadStripWidth)));
  // A point of the hump: `w` metres left of the path's curve at u.
  auto at = [&](double u, double w) {
    std::array<Vector2d, 4> d;
    road.eval(u, d);
    const Vector2d left = Vector2d(-d[1].y(), d[1].x()).normalized(), p = d[0] + w * left;
    return Vector3d(p.x(), p.y(), kRoadSurfaceHeight + kBumpLift + terrain.bump_height(u));
  };
  for (const Terrain::Bump& b : terrain.bumps()) {
    for (int i = 0; i < kBumpRows; ++i) {
      const double u0 = b.u + b.half_u * (2.0 * i / kBumpRows - 1);
      const double u1 = b.u + b.half_u * (2.0 * (i + 1) / kBumpRows - 1);
      const float s0 = static_cast<float>(kBumpLength * i / kBumpRows);
      const float s1 = static_cast<float>(kBumpLength * (i + 1) / kBumpRows);
      for (int k = 0; k < strips; ++k) {
        const double w0 = half_width * (2.0 * k / strips - 1);
        const double w1 = half_width * (2.0 * (k + 1) / strips - 1);
        const float f0 = static_cast<float>(w0), f1 = static_cast<float>(w1);
        scene.add_quad(at(u0, w0), at(u1, w0), at(u1, w1), at(u0, w1), {s0, f0}, {s1, f0}, {s1, f1},
                       {s0, f1}, material);
      }
    }
  }
}

namespace {

constexpr double kFootprintTolerance = 0.05;  // m: wheels and lamp heads at the edge count
constexpr double kGridCell = 8.0;             // m: cells of the footprint lookup

// The lowest hill under a footprint (corners, edge midpoints, centre): the height the
// object is moved up by, so its base is nowhere above the ground.
double lowest_hill(const Terrain& terrain, const Footprint& f) {
  const Vector2d ey(-f.axis.y(), f.axis.x());
  double lowest = 1e300;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      lowest = std::min(lowest, terrain.height(f.center + i * f.hx * f.axis + j * f.hy * ey));
  return lowest;
}

// The footprints by the cells of a uniform grid their bounding boxes overlap.
class FootprintGrid {
 public:
  explicit FootprintGrid(const std::vector<Footprint>& placed) : placed_(placed) {
    if (placed.empty()) return;
    lo_ = hi_ = placed.front().center;
    for (const Footprint& f : placed)
      lo_ = lo_.cwiseMin(f.center - Vector2d::Constant(reach(f))),
      hi_ = hi_.cwiseMax(f.center + Vector2d::Constant(reach(f)));
    nx_ = static_cast<int>((hi_.x() - lo_.x()) / kGridCell) + 1;
    ny_ = static_cast<int>((hi_.y() - lo_.y()) / kGridCell) + 1;
    cells_.resize(static_cast<std::size_t>(nx_) * ny_);
    for (std::size_t k = 0; k < placed.size(); ++k) {
      const Vector2d r = Vector2d::Constant(reach(placed[k]));
      const auto [i0, j0] = cell(placed[k].center - r);
      const auto [i1, j1] = cell(placed[k].center + r);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
          cells_[static_cast<std::size_t>(j) * nx_ + i].push_back(static_cast<int>(k));
    }
  }
  // The footprints placed before footprint k that touch it (a building's wing its main
  // block: they move as one).
  std::vector<int> touching_earlier(std::size_t k) const {
    std::vector<int> out;
    const Vector2d r = Vector2d::Constant(reach(placed_[k]));
    const auto [i0, j0] = cell(placed_[k].center - r);
    const auto [i1, j1] = cell(placed_[k].center + r);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        for (const int o : cells_[static_cast<std::size_t>(j) * nx_ + i])
          if (o < static_cast<int>(k) && overlaps(placed_[o], placed_[k], kFootprintTolerance))
            out.push_back(o);
    return out;
  }
  // The first footprint placed that contains p (within kFootprintTolerance), or -1.
  int find(const Vector2d& p) const {
    if (cells_.empty() || (p.array() < lo_.array()).any() || (p.array() > hi_.array()).any())
      return -1;
    const auto [i, j] = cell(p);
    for (const int k : cells_[static_cast<std::size_t>(j) * nx_ + i]) {
      Footprint f = placed_[k];
      f.hx += kFootprintTolerance;
      f.hy += kFootprintTolerance;
      if (contains(f, p)) return k;
    }
    return -1;
  }

 private:
  static double reach(const Footprint& f) { return std::hypot(f.hx, f.hy) + kFootprintTolerance; }
  std::pair<int, int> cell(const Vector2d& p) const {
    return {std::clamp(static_cast<int>((p.x() - lo_.x()) / kGridCell), 0, nx_ - 1),
            std::clamp(static_cast<int>((p.y() - lo_.y()) / kGridCell), 0, ny_ - 1)};
  }
  const std::vector<Footprint>& placed_;
  Vector2d lo_ = Vector2d::Zero(), hi_ = Vector2d::Zero();
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> cells_;  // footprint indices, in placement order
};

}  // namespace

void settle_on_terrain(Scene& scene, std::size_t first_object_vertex, const Terrain& terrain,
                       const std::vector<Footprint>& placed) {
  const float lift = static_cast<float>(raised_ground_z(terrain));
  for (std::size_t i = first_object_vertex; i < scene.vertices.size(); ++i) {
    Eigen::Vector3f& v = scene.vertices[i];
    // Exactly 0: a base built on the flat ground (boxes, poles, trunks at z = 0).
    if (terrain.has_hills() && v.z() == 0.0f) v.z() = -static_cast<float>(kFoundationDepth);
    v.z() += lift;
  }
  if (!terrain.has_hills()) return;
  // Objects move rigidly with their footprint; the ground, the road and what stands in no
  // footprint (fence posts and rails between segments) follow the hills vertex by vertex.
  const FootprintGrid grid(placed);
  // Touching footprints share the lowest rise of their group (union by the earliest).
  std::vector<std::size_t> group(placed.size());
  std::vector<double> rise(placed.size());
  for (std::size_t k = 0; k < placed.size(); ++k) {
    group[k] = k;
    for (const int o : grid.touching_earlier(k))
      group[k] = std::min(group[k], group[static_cast<std::size_t>(o)]);
    rise[k] = lowest_hill(terrain, placed[k]);
    rise[group[k]] = std::min(rise[group[k]], rise[k]);
  }
  for (std::size_t k = 0; k < placed.size(); ++k)
    rise[k] = rise[group[k]];
  for (std::size_t i = 0; i < scene.vertices.size(); ++i) {
    Eigen::Vector3f& v = scene.vertices[i];
    const Vector2d p = v.head<2>().cast<double>();
    const int k = i >= first_object_vertex ? grid.find(p) : -1;
    v.z() += static_cast<float>(k >= 0 ? rise[static_cast<std::size_t>(k)] : terrain.height(p));
  }
}

}  // namespace rmgs::sim::campus
