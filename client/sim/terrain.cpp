#include "sim/terrain.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "sim/noise.hpp"
#include "sim/presets.hpp"
#include "sim/scene.hpp"

namespace rmgs::sim {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
// Relative wavelengths of the three waves: not multiples of each other, so the sum does
// not repeat within a campus.
constexpr double kWavelengthFactor[3] = {1.0, 0.77, 1.3};
constexpr double kMinWavelength = 20.0;  // m: shorter is a bump, not a hill
constexpr double kMaxKerb = 0.3;         // m: higher is a wall, not a kerb
constexpr double kMaxBump = 0.15;        // m: a tall speed bump
constexpr double kMaxBumpsPerKm = 100;   // one every 10 m

void validate(const TerrainEffects& e, bool have_road) {
  if (!(e.hill_amplitude_m >= 0) || !(e.kerb_height_m >= 0) || !(e.kerb_height_m <= kMaxKerb))
    throw core::InputError("terrain: kerb_height_m must be in [0, 0.3] m, hill_amplitude_m >= 0");
  if (e.hill_amplitude_m > 0 && !(e.hill_wavelength_m >= kMinWavelength))
    throw core::InputError("terrain: hills need hill_wavelength_m >= 20 m");
  if (!(e.bump_height_m >= 0) || !(e.bump_height_m <= kMaxBump))
    throw core::InputError("terrain: bump_height_m must be in [0, 0.15] m");
  if (e.bump_height_m > 0 && !(e.bumps_per_km >= 1 && e.bumps_per_km <= kMaxBumpsPerKm))
    throw core::InputError("terrain: speed humps need bumps_per_km in [1, 100]");
  if (e.bump_height_m > 0 && !have_road)
    throw core::InputError("terrain: speed humps need the road they lie across");
}

}  // namespace

Terrain::Terrain(const TerrainEffects& effects, std::uint64_t seed,
                 const std::optional<LoopCurve>& road)
    : effects_(effects) {
  validate(effects, road.has_value());
  const std::uint64_t key = derive_seed(seed, 0x48494C4C /* "HILL" */);
  const double heading = kTwoPi * hashed_uniform(key, 0);
  for (int i = 0; i < 3; ++i) {
    // About 120° apart (±17°), so the hills are not ridges along one direction.
    const double dir = heading + i * kTwoPi / 3 + 0.6 * (hashed_uniform(key, 1 + i) - 0.5);
    const double k = has_hills() ? kTwoPi / (effects.hill_wavelength_m * kWavelengthFactor[i]) : 0;
    waves_[i].k = k * Eigen::Vector2d(std::cos(dir), std::sin(dir));
    waves_[i].phase = kTwoPi * hashed_uniform(key, 4 + i);
    waves_[i].sin_phase = std::sin(waves_[i].phase);
  }
  if (!has_bumps()) return;
  road_ = road;
  // Evenly spaced, each moved by up to ±15 % of the spacing: humps at odd places, none in
  // the level start (the first is at least 0.35 spacings from it).
  const double length = road->length();
  const int n = std::max(1, static_cast<int>(std::lround(length * effects.bumps_per_km / 1000)));
  const std::uint64_t bump_key = derive_seed(seed, 0x42554D50 /* "BUMP" */);
  for (int i = 0; i < n; ++i) {
    const double u = (i + 0.5 + 0.3 * (hashed_uniform(bump_key, i) - 0.5)) / n;
    std::array<Eigen::Vector2d, 4> d;
    road->eval(u, d);
    bumps_.push_back({u, 0.5 * kBumpLength / d[1].norm()});
  }
}

void Terrain::bump_jets(double u, PathJet& height, PathJet& slope) const {
  height = slope = PathJet{};
  const double f = u - std::floor(u);
  for (const Bump& b : bumps_) {
    if (!(std::abs(f - b.u) < b.half_u)) continue;
    // b cos⁴(k x), zero with its first three derivatives at x = ±half_u.
    const double k = 0.5 * M_PI / b.half_u, A = effects_.bump_height_m;
    const PathJet c = cos(k * PathJet{f - b.u, 1, 0}), s = sin(k * PathJet{f - b.u, 1, 0});
    const PathJet c2 = c * c;
    height = A * (c2 * c2);
    slope = (-4 * A * k) * (c2 * c * s);
    return;
  }
}

double Terrain::bump_height(double u) const {
  PathJet h, slope;
  bump_jets(u, h, slope);
  return h.v;
}

template <class T>
T Terrain::hills(const T& x, const T& y) const {
  using std::exp;
  using std::sin;
  const double A = effects_.hill_amplitude_m;
  T waves{};
  for (const Wave& w : waves_)
    waves = waves + A * (sin(w.k.x() * x + w.k.y() * y + w.phase) + -w.sin_phase);
  const double c = -0.5 / (kLevelRadius * kLevelRadius);
  const T level = -1.0 * exp(c * (x * x + y * y)) + 1.0;  // w(r)
  return level * waves;
}

template <class T>
T Terrain::hills_with_gradient(const T& x, const T& y, T& gx, T& gy) const {
  using std::cos;
  using std::exp;
  using std::sin;
  const double A = effects_.hill_amplitude_m;
  T waves{}, wx{}, wy{};
  for (const Wave& w : waves_) {
    const T arg = w.k.x() * x + w.k.y() * y + w.phase;
    waves = waves + A * (sin(arg) + -w.sin_phase);
    const T slope = A * cos(arg);
    wx = wx + w.k.x() * slope;
    wy = wy + w.k.y() * slope;
  }
  const double c = -0.5 / (kLevelRadius * kLevelRadius);
  const T e = exp(c * (x * x + y * y));
  const T level = -1.0 * e + 1.0;
  // d/dx of 1 - exp(c r²) is -2 c x exp(c r²).
  gx = (-2.0 * c) * (x * e) * waves + level * wx;
  gy = (-2.0 * c) * (y * e) * waves + level * wy;
  return level * waves;
}

double Terrain::pavement_height() const {
  return has_kerbs() ? kRoadSurfaceHeight + effects_.kerb_height_m : 0.0;
}

double Terrain::height(const Eigen::Vector2d& p) const {
  return has_hills() ? hills(p.x(), p.y()) : 0.0;
}

Eigen::Vector2d Terrain::gradient(const Eigen::Vector2d& p) const {
  if (!has_hills()) return Eigen::Vector2d::Zero();
  double gx = 0, gy = 0;
  hills_with_gradient(p.x(), p.y(), gx, gy);
  return {gx, gy};
}

Terrain::Road Terrain::road(double u, const double x[4], const double y[4]) const {
  Road r;
  if (!has_hills() && !has_bumps()) return r;
  // 1 / |(x', y')| as a jet (needs the curve's third derivative): metres of road per u.
  const PathJet dx{x[1], x[2], x[3]}, dy{y[1], y[2], y[3]};
  const PathJet inv = rsqrt(dx * dx + dy * dy);
  // The grade along the heading and the slope up to the left: body z on the road's normal
  // means tan(pitch) = -grade and tan(roll) = cross slope · cos(pitch).
  PathJet along, across;
  if (has_hills()) {
    const PathJet X{x[0], x[1], x[2]}, Y{y[0], y[1], y[2]};
    const PathJet tx = dx * inv, ty = dy * inv;
    PathJet gx, gy;
    r.height = hills_with_gradient(X, Y, gx, gy);
    along = gx * tx + gy * ty;
    across = gy * tx - gx * ty;
  }
  if (has_bumps()) {  // a hump lies across the road: it only pitches the vehicle
    PathJet h, slope;
    bump_jets(u, h, slope);
    r.height = r.height + h;
    along = along + slope * inv;
  }
  r.pitch = -atan(along);
  r.roll = atan(across * cos(r.pitch));
  return r;
}

nlohmann::json Terrain::waves_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (const Wave& w : waves_) {
    const double k = w.k.norm();
    out.push_back({{"amplitude_m", effects_.hill_amplitude_m},
                   {"wavelength_m", k > 0 ? kTwoPi / k : 0.0},
                   {"direction_deg", std::atan2(w.k.y(), w.k.x()) * 180.0 / M_PI},
                   {"phase_rad", w.phase}});
  }
  return out;
}

nlohmann::json Terrain::bumps_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (const Bump& b : bumps_) {
    const Eigen::Vector2d p = road_->point(b.u);
    out.push_back({{"u", b.u},
                   {"crest_xy_m", {p.x(), p.y()}},
                   {"height_m", effects_.bump_height_m},
                   {"length_m", kBumpLength}});
  }
  return out;
}

bool terrain_applies(const SimPreset& preset) {
  return preset.corridors.empty() && preset.layout.corridors.empty() &&
         !(preset.layout.facade_street.bay_m > 0) && preset.trajectory.ground_slope.isZero();
}

std::shared_ptr<const Terrain> make_terrain(const TerrainEffects& effects,
                                            const SimPreset& preset) {
  if (!(effects.hill_amplitude_m > 0) && !(effects.kerb_height_m > 0) &&
      !(effects.bump_height_m > 0))
    return nullptr;
  std::optional<LoopCurve> road;  // the trajectory's own curve (the same fit)
  if (effects.bump_height_m > 0)
    road = LoopCurve::fit(preset.trajectory.waypoints, preset.trajectory.harmonics);
  auto terrain = std::make_shared<const Terrain>(effects, preset.seed, road);  // validates
  return terrain_applies(preset) ? terrain : nullptr;
}

nlohmann::json terrain_truth_json(const Terrain* terrain, const Trajectory& trajectory) {
  if (!terrain) return {{"applied", false}};
  double lo = 1e300, hi = -1e300, grade = 0, cross = 0;
  constexpr int kSamples = 4000;  // per loop: every ~0.1 m on campus_loop
  for (int i = 0; i < kSamples; ++i) {
    std::array<Eigen::Vector2d, 4> d;
    trajectory.curve().eval(static_cast<double>(i) / kSamples, d);
    const double h = terrain->height(d[0]);
    const Eigen::Vector2d g = terrain->gradient(d[0]), t = d[1].normalized();
    lo = std::min(lo, h);
    hi = std::max(hi, h);
    grade = std::max(grade, std::abs(g.dot(t)));
    cross = std::max(cross, std::abs(g.dot(Eigen::Vector2d(-t.y(), t.x()))));
  }
  return {{"applied", true},
          {"level_radius_m", kLevelRadius},
          {"waves", terrain->waves_json()},
          {"speed_humps", terrain->bumps_json()},
          {"kerb_height_m", terrain->effects().kerb_height_m},
          {"pavement_width_m", terrain->has_kerbs() ? kPavementWidth : 0.0},
          {"road_height_range_m", nlohmann::json::array({lo, hi})},
          {"road_max_grade", grade},
          {"road_max_cross_slope", cross}};
}

}  // namespace rmgs::sim
