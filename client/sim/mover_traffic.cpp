#include "sim/mover_traffic.hpp"

#include "sim/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "core/error.hpp"
#include "sim/noise.hpp"

namespace rmgs::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr double kStepS = 0.1;         // track sampling
constexpr double kKerbOffsetM = 0.1;   // walkers' line beyond the road edge
constexpr double kParkedInsetM = 1.2;  // parked cars' centre inside the road edge
constexpr double kBayM = 7.0;          // parking bay pitch
constexpr double kCarGapM = 8.0;       // least spacing of oncoming cars (centre to centre)
constexpr double kMinCarRoadHalfM = 3.0;
constexpr double kAlongWalkS = 5.0;  // crossings: along the kerb before and after
constexpr double kCarHalfLengthM = 2.4, kCarHalfWidthM = 0.95;

void require(bool ok, const std::string& what) {
  if (!ok) throw core::InputError("movers: " + what);
}

// Sequential counter-based draws of one key (order-defined, platform-independent).
class Draws {
 public:
  explicit Draws(std::uint64_t key) : key_(key) {}
  double uniform() { return hashed_uniform(key_, next_++); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  std::size_t index(std::size_t n) {
    return std::min(n - 1, static_cast<std::size_t>(uniform() * static_cast<double>(n)));
  }
  double sign() { return uniform() < 0.5 ? -1.0 : 1.0; }
  // floor(rate) or one more, the mean being rate.
  int count(double rate) {
    const double f = std::floor(rate);
    return static_cast<int>(f) + (uniform() < rate - f ? 1 : 0);
  }

 private:
  std::uint64_t key_;
  std::uint64_t next_ = 0;
};

// The road as the movers use it: arc length, offsets, ground height, corridors, and the
// rig's path parameter u at each arc length.
struct RoadFrame {
  RoadCenterline road;
  double half_width;
  Vector2d slope;
  std::vector<CorridorSpec> corridors;
  std::shared_ptr<const Terrain> terrain;  // hills and kerbs (null: flat); humps not followed
  std::vector<double> arc_of_u;            // arc length at u = k / (size - 1)

  RoadFrame(const CampusLayout& layout, const LoopCurve& curve)
      : road(layout.road_centerline),
        half_width(layout.road_half_width),
        slope(layout.ground_slope),
        corridors(layout.corridors),
        terrain(layout.terrain) {
    constexpr int kN = 4096;
    arc_of_u.resize(kN + 1, 0.0);
    Vector2d prev = curve.point(0);
    for (int k = 1; k <= kN; ++k) {
      const Vector2d p = curve.point(static_cast<double>(k) / kN);
      arc_of_u[k] = arc_of_u[k - 1] + (p - prev).norm();
      prev = p;
    }
    const double scale = road.length() / arc_of_u.back();  // chords of the 1 m polyline
    for (double& a : arc_of_u)
      a *= scale;
  }

  double u_at(double s) const {
    s = std::fmod(std::fmod(s, road.length()) + road.length(), road.length());
    const auto it = std::upper_bound(arc_of_u.begin(), arc_of_u.end(), s);
    const std::size_t k = std::clamp<std::size_t>(it - arc_of_u.begin(), 1, arc_of_u.size() - 1);
    const double f = (s - arc_of_u[k - 1]) / std::max(arc_of_u[k] - arc_of_u[k - 1], 1e-9);
    return (static_cast<double>(k - 1) + f) / static_cast<double>(arc_of_u.size() - 1);
  }

  bool in_corridor(const Vector2d& p) const {
    for (const CorridorSpec& c : corridors) {
      const Vector2d axis = c.end - c.start;
      const double len = axis.norm(), a = (p - c.start).dot(axis) / len;
      const double lateral = std::abs((p - c.start).dot(Vector2d(-axis.y(), axis.x())) / len);
      if (a > -1 && a < len + 1 && lateral < 0.5 * c.width + c.wall_thickness + 1) return true;
    }
    return false;
  }

  // The body origin at arc s and lateral offset, heading `heading` rad off the road's +s.
  MoverSample at(double s, double lateral, double heading, bool on_road) const {
    const RoadCenterline::Sample c = road.at(s);
    const Vector2d p = c.point + lateral * c.left;
    MoverSample m;
    // On the hills; off the road on the pavement, which kerbs raise above the road.
    const double hills = terrain ? terrain->height(p) : 0.0;
    const double kerb = terrain ? terrain->pavement_height() : 0.0;
    m.position =
        Vector3d(p.x(), p.y(), slope.dot(p) + hills + (on_road ? kRoadSurfaceHeight : kerb));
    m.yaw = std::atan2(c.tangent.y(), c.tangent.x()) + heading;
    m.present = !in_corridor(p);
    return m;
  }
};

double wrapped_gap(double a, double b, double length) {
  const double d = std::fmod(std::abs(a - b), length);
  return std::min(d, length - d);
}

std::vector<MoverSample> sample_track(double t0, double t1,
                                      const std::function<MoverSample(double)>& place) {
  const int n = static_cast<int>(std::ceil((t1 - t0) / kStepS - 1e-9)) + 1;
  std::vector<MoverSample> out;
  out.reserve(n);
  for (int k = 0; k < n; ++k)
    out.push_back(place(t0 + k * kStepS));
  return out;
}

MoverPart part(MoverPart::Kind kind, Vector3f center, Vector3f size, Vector3f albedo, float refl) {
  return {kind, center, size, albedo, refl};
}

// Legs, torso and head as stacked cylinders; saturated clothes, unlike the campus's greens,
// greys and bricks.
std::vector<MoverPart> pedestrian_parts(Draws& d) {
  static const Vector3f shirts[] = {{0.70f, 0.05f, 0.05f}, {0.05f, 0.15f, 0.70f},
                                    {0.80f, 0.65f, 0.05f}, {0.70f, 0.05f, 0.50f},
                                    {0.85f, 0.30f, 0.02f}, {0.05f, 0.60f, 0.65f}};
  static const Vector3f trousers[] = {
      {0.05f, 0.05f, 0.08f}, {0.10f, 0.12f, 0.25f}, {0.25f, 0.20f, 0.15f}};
  const float h = static_cast<float>(d.uniform(1.55, 1.9)),
              r = static_cast<float>(d.uniform(0.2, 0.26));
  const float refl = static_cast<float>(d.uniform(0.25, 0.45));
  const Vector3f shirt = shirts[d.index(6)], legs = trousers[d.index(3)];
  return {part(MoverPart::kCylinder, {0, 0, 0}, {0.8f * r, 0.8f * r, 0.47f * h}, legs, refl),
          part(MoverPart::kCylinder, {0, 0, 0.47f * h}, {r, r, 0.38f * h}, shirt, refl),
          part(MoverPart::kCylinder, {0, 0, 0.85f * h}, {0.45f * r, 0.45f * r, 0.15f * h},
               {0.55f, 0.38f, 0.28f}, 0.35f)};
}

// Body and cabin boxes (dark glass); no wheels: the body starts 0.15 m above the road.
std::vector<MoverPart> car_parts(Draws& d) {
  struct Paint {
    Vector3f albedo;
    float reflectivity;
  };
  static const Paint paints[] = {{{0.60f, 0.03f, 0.03f}, 0.30f}, {{0.03f, 0.08f, 0.45f}, 0.25f},
                                 {{0.80f, 0.80f, 0.80f}, 0.80f}, {{0.45f, 0.47f, 0.50f}, 0.55f},
                                 {{0.03f, 0.03f, 0.03f}, 0.08f}, {{0.75f, 0.55f, 0.02f}, 0.40f}};
  const float len = static_cast<float>(d.uniform(4.0, 4.8)),
              wid = static_cast<float>(d.uniform(1.7, 1.9));
  const Paint& paint = paints[d.index(6)];
  return {part(MoverPart::kBox, {0, 0, 0.55f}, {0.5f * len, 0.5f * wid, 0.4f}, paint.albedo,
               paint.reflectivity),
          part(MoverPart::kBox, {-0.1f * len, 0, 1.2f}, {0.275f * len, 0.45f * wid, 0.25f},
               {0.04f, 0.05f, 0.06f}, 0.05f)};
}

struct World {
  const MoverEffects& fx;
  const RoadFrame& road;
  const Trajectory& traj;
  double duration_s;
  double t_end;  // tracks end here
  std::uint64_t seed;
  bool cars_fit;
  std::vector<Mover> movers;
  std::vector<double> car_arcs0;  // oncoming cars' arc at t = 0 (all at car_speed_mps)
  std::vector<double> crossing_arcs;

  Mover& add(const char* kind, std::vector<MoverPart> parts) {
    Mover m;
    m.id = static_cast<std::uint32_t>(movers.size());
    m.kind = kind;
    m.parts = std::move(parts);
    movers.push_back(std::move(m));
    return movers.back();
  }
  double length() const { return road.road.length(); }
};

void add_walkers(World& w) {
  Draws d(derive_seed(w.seed, 0x57414C4B /* "WALK" */));
  const int n = d.count(w.fx.pedestrians_per_100m * w.length() / 100);
  const double lateral = w.road.half_width + kKerbOffsetM;
  for (int i = 0; i < n; ++i) {
    const double side = d.sign(), dir = d.sign(), s0 = d.uniform(0, w.length());
    const double v = w.fx.pedestrian_speed_mps * d.uniform(0.8, 1.2);
    Mover& m = w.add("pedestrian", pedestrian_parts(d));
    m.samples = sample_track(0, w.t_end, [&](double t) {
      return w.road.at(s0 + dir * v * t, side * lateral, dir > 0 ? 0 : M_PI, false);
    });
  }
}

void add_traffic(World& w) {
  if (!w.cars_fit || w.fx.cars_per_100m <= 0) return;
  Draws d(derive_seed(w.seed, 0x43415253 /* "CARS" */));
  const int n = d.count(w.fx.cars_per_100m * w.length() / 100);
  const double pitch = w.length() / std::max(n, 1), v = w.fx.car_speed_mps;
  // Evenly pitched with a jitter that keeps kCarGapM between neighbours.
  const double jitter = std::max(0.0, pitch - kCarGapM);
  for (int i = 0; i < n; ++i) {
    const double s0 = i * pitch + d.uniform(0, jitter);
    w.car_arcs0.push_back(s0);
    Mover& m = w.add("car", car_parts(d));
    m.samples = sample_track(0, w.t_end, [&](double t) {
      return w.road.at(s0 - v * t, 0.5 * w.road.half_width, M_PI, true);
    });
  }
}

// Whether an oncoming car is where a crossing pedestrian (lateral lat(t)) is at some t.
bool meets_traffic(const World& w, double s, double t0, double t1,
                   const std::function<double(double)>& lateral) {
  const double lane = 0.5 * w.road.half_width;
  for (double t = t0; t <= t1; t += 0.05) {
    if (std::abs(lateral(t) - lane) > kCarHalfWidthM + 0.5) continue;
    for (const double s0 : w.car_arcs0)
      if (wrapped_gap(s0 - w.fx.car_speed_mps * t, s, w.length()) < kCarHalfLengthM + 0.6)
        return true;
  }
  return false;
}

void add_crossings(World& w) {
  if (w.fx.crossings_per_100m <= 0) return;
  Draws d(derive_seed(w.seed, 0x43524F53 /* "CROS" */));
  double u_end, du, ddu, dddu;
  w.traj.path_parameter(w.duration_s, u_end, du, ddu, dddu);
  const double kerb = w.road.half_width + kKerbOffsetM;
  const double clear = std::max(1.5, 4.0 / std::max(w.traj.cruise_speed(), 0.1));
  for (int lap = 0; lap < static_cast<int>(std::ceil(u_end)); ++lap) {
    const int n = d.count(w.fx.crossings_per_100m * w.length() / 100);
    for (int i = 0; i < n; ++i) {
      const double s = d.uniform(0, w.length()), side = d.sign(), dir = d.sign();
      const double v = w.fx.pedestrian_speed_mps * d.uniform(0.8, 1.2);
      std::vector<MoverPart> parts = pedestrian_parts(d);
      const double t_rig = time_at_loops(w.traj, lap + w.road.u_at(s), w.duration_s);
      if (t_rig >= w.duration_s) continue;
      const double cross_s = 2 * kerb / v;
      double t_b = t_rig - clear - cross_s;  // starts across
      const auto lateral = [&](double t) {
        return side * kerb - side * std::clamp(t - t_b, 0.0, cross_s) * v;
      };
      for (int tries = 0; tries < 30 && meets_traffic(w, s, t_b, t_b + cross_s, lateral); ++tries)
        t_b -= 1.0;  // wait at the kerb for a gap: cross a second earlier instead
      const double t_a = t_b - kAlongWalkS, t_c = t_b + cross_s;
      if (t_a < 0 || meets_traffic(w, s, t_b, t_c, lateral)) continue;
      w.crossing_arcs.push_back(s);
      Mover& m = w.add("crossing_pedestrian", std::move(parts));
      m.start_s = t_a;
      m.samples = sample_track(t_a, t_c + kAlongWalkS, [&](double t) {
        if (t < t_b)
          return w.road.at(s - dir * v * (t_b - t), side * kerb, dir > 0 ? 0 : M_PI, false);
        if (t > t_c)
          return w.road.at(s + dir * v * (t - t_c), -side * kerb, dir > 0 ? 0 : M_PI, false);
        return w.road.at(s, lateral(t), -side * 0.5 * M_PI, true);
      });
    }
  }
}

void add_parked(World& w) {
  if (!w.cars_fit || w.fx.parked_cars_per_100m <= 0) return;
  const std::uint64_t key = derive_seed(derive_seed(w.seed, 0x5041524B /* "PARK" */),
                                        static_cast<std::uint64_t>(w.fx.session));
  double u_end, du, ddu, dddu;
  w.traj.path_parameter(w.duration_s, u_end, du, ddu, dddu);
  const double occupancy = w.fx.parked_cars_per_100m * kBayM / 100;
  const int bays = static_cast<int>(w.length() / kBayM);
  const int laps = static_cast<int>(std::ceil(u_end + 0.5));
  for (int b = 0; b < bays; ++b) {
    const double s = (b + 0.5) * kBayM, u = w.road.u_at(s);
    bool near_crossing = false;
    for (const double c : w.crossing_arcs)
      near_crossing |= wrapped_gap(c, s, w.length()) < 5.0;
    if (near_crossing) continue;
    for (int lap = 0; lap < laps; ++lap) {
      Draws d(mix64(key ^ (static_cast<std::uint64_t>(b) << 16 | static_cast<std::uint64_t>(lap))));
      if (d.uniform() >= occupancy) continue;
      std::vector<MoverPart> parts = car_parts(d);
      // Bay changes while the rig is half a lap away: never in view of a rig that passes it.
      const double t0 = time_at_loops(w.traj, lap + u - 0.5, w.t_end);
      const double t1 =
          lap + u + 0.5 > u_end ? w.t_end : time_at_loops(w.traj, lap + u + 0.5, w.t_end);
      if (!(t1 > t0)) continue;
      const MoverSample at = w.road.at(s, -(w.road.half_width - kParkedInsetM), 0, true);
      if (!at.present) continue;
      Mover& m = w.add("parked_car", std::move(parts));
      m.start_s = t0;
      m.step_s = t1 - t0;
      m.samples = {at, at};
    }
  }
}

}  // namespace

void validate_mover_effects(const MoverEffects& e) {
  const double values[] = {e.pedestrians_per_100m,
                           e.crossings_per_100m,
                           e.pedestrian_speed_mps,
                           e.cars_per_100m,
                           e.car_speed_mps,
                           e.parked_cars_per_100m,
                           e.session};
  for (const double v : values)
    require(std::isfinite(v) && v >= 0, "every value must be a finite number >= 0");
  require(e.pedestrians_per_100m + e.crossings_per_100m == 0 || e.pedestrian_speed_mps > 0,
          "pedestrians need pedestrian_speed_mps > 0");
  require(e.pedestrian_speed_mps <= 3, "pedestrian_speed_mps must be at most 3");
  require(e.cars_per_100m == 0 || e.car_speed_mps > 0, "cars need car_speed_mps > 0");
  require(e.car_speed_mps <= 30, "car_speed_mps must be at most 30");
  require(e.cars_per_100m <= 100 / kCarGapM, "cars_per_100m must be at most 12.5");
  require(e.parked_cars_per_100m <= 100 / kBayM, "parked_cars_per_100m must be at most 14.3");
  require(e.session == std::floor(e.session) && e.session < 1e9, "session must be a whole number");
}

bool any_movers(const MoverEffects& e) {
  return e.pedestrians_per_100m > 0 || e.crossings_per_100m > 0 || e.cars_per_100m > 0 ||
         e.parked_cars_per_100m > 0;
}

double time_at_loops(const Trajectory& trajectory, double loops, double t_end) {
  double u, du, ddu, dddu;
  trajectory.path_parameter(t_end, u, du, ddu, dddu);
  if (loops <= 0) return 0;
  if (u < loops) return t_end;
  double lo = 0, hi = t_end;  // u(t) is non-decreasing
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    trajectory.path_parameter(mid, u, du, ddu, dddu);
    (u < loops ? lo : hi) = mid;
  }
  return hi;
}

std::vector<Mover> make_movers(const MoverEffects& effects, const CampusLayout& layout,
                               const Trajectory& trajectory, double duration_s,
                               std::uint64_t seed) {
  validate_mover_effects(effects);
  if (!any_movers(effects)) return {};
  const RoadFrame road(layout, trajectory.curve());
  World w{effects,
          road,
          trajectory,
          duration_s,
          duration_s + 0.5,
          seed,
          layout.road_half_width >= kMinCarRoadHalfM,
          {},
          {},
          {}};
  add_walkers(w);
  add_traffic(w);  // before the crossings: they wait for gaps in it
  add_crossings(w);
  add_parked(w);  // after the crossings: no car parks where people cross
  return std::move(w.movers);
}

}  // namespace rmgs::sim
