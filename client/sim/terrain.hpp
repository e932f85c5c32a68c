// Non-flat ground for the road presets (issue 19 item 1, "Motion"): smooth hills that the
// ground mesh, the objects on it and the vehicle all follow, kerbs that put the road a step
// below the pavement, and speed humps. Each is a realism effect (realism.hpp, group
// "terrain"): all options 0 is the flat campus, built and driven exactly as without them.
//
// Hills: h(x, y) = w(r) · Σ_i A [sin(k_i · p + φ_i) - sin φ_i], three plane waves with seeded
// directions (about 120° apart), wavelengths λ, 0.77 λ and 1.3 λ and seeded phases, in the
// scene frame (scene.hpp). w(r) = 1 - exp(-r² / 2R²), R = kLevelRadius: the ground is level
// and at height 0 around the origin, where the vehicle stands still at the start, so the
// first pose stays the identity (trajectory.hpp). One wave's steepest grade is 2π A / λ;
// where the waves add up the grade reaches about twice that.
//
// Kerbs: the pavement (kPavementWidth wide along both road edges) and all the ground beyond
// it stand kerb_height_m above the road surface; every object off the road stands on it.
//
// Speed humps: bumps_per_km humps across the carriageway (at seeded places, about evenly
// spaced), each b cos⁴(π x / kBumpLength) high at x metres from its crest (smooth to the
// third derivative where it meets the road). The vehicle rides over them rigidly, without
// suspension: its height rises by the hump under the IMU and its pitch follows the hump's
// slope, so the IMU feels each one (4 b (π / kBumpLength)² v² of vertical acceleration at
// the crest: 0.35 m/s² at 2 m/s, 12 m/s² at 12 m/s for a 3 cm hump).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/loop_curve.hpp"
#include "sim/path_jet.hpp"

namespace rmgs::sim {

struct SimPreset;
class Trajectory;

// The realism options (realism.hpp keys terrain.*).
struct TerrainEffects {
  double hill_amplitude_m = 0;   // A: each wave's amplitude, m (0: no hills)
  double hill_wavelength_m = 0;  // λ: the first wave's wavelength, m (>= 20 when A > 0)
  double kerb_height_m = 0;      // step from the road surface up to the pavement, m (<= 0.3)
  double bump_height_m = 0;      // b: speed hump height, m (<= 0.15; 0: no humps)
  double bumps_per_km = 0;       // speed humps per km of road (1 .. 100 when b > 0)
};

inline constexpr double kLevelRadius = 10.0;   // m: R, the level area around the origin
inline constexpr double kPavementWidth = 3.0;  // m of pavement beyond each road edge (kerbs)
inline constexpr double kBumpLength = 3.7;     // m: a speed hump's length along the road

class Terrain {
 public:
  // Throws core::InputError for an amplitude without a wavelength of at least 20 m, or a
  // kerb over 0.3 m, and for humps without `road` (the path's curve, scene frame: they
  // lie across it) or out of their ranges. `seed` draws the waves and the humps' places.
  Terrain(const TerrainEffects& effects, std::uint64_t seed,
          const std::optional<LoopCurve>& road = std::nullopt);

  const TerrainEffects& effects() const { return effects_; }
  bool has_hills() const { return effects_.hill_amplitude_m > 0; }
  bool has_kerbs() const { return effects_.kerb_height_m > 0; }
  bool has_bumps() const { return effects_.bump_height_m > 0; }

  // Height of the pavement, and of all the ground beyond it, above the hills, m: the road
  // surface (kRoadSurfaceHeight, scene.hpp) plus the kerb; 0 without kerbs.
  double pavement_height() const;
  // Height of the hills above the flat campus at p = (x, y) (scene frame), m.
  double height(const Eigen::Vector2d& p) const;
  // (dh/dx, dh/dy): the grade along x and y (0.05 = 5 %).
  Eigen::Vector2d gradient(const Eigen::Vector2d& p) const;

  // The road under a vehicle at path parameter u (loops travelled) at (x(u), y(u)) heading
  // along the path, from x and y and their u-derivatives up to the third (LoopCurve::eval):
  // the height of the hills and humps, and the ZYX Euler pitch (+ nose down) and roll
  // (+ left side up) that put the body z axis on the road's normal, each with its first two
  // u-derivatives.
  struct Road {
    PathJet height, pitch, roll;  // m, rad, rad
  };
  Road road(double u, const double x[4], const double y[4]) const;

  // A speed hump: its crest at path parameter `u` (in [0, 1), every loop), reaching
  // `half_u` either side (kBumpLength / 2 in metres of the curve there).
  struct Bump {
    double u = 0, half_u = 0;
  };
  const std::vector<Bump>& bumps() const { return bumps_; }
  // The humps' height at path parameter u, m (0 between them).
  double bump_height(double u) const;
  // The curve the humps lie across (set when the terrain has humps).
  const std::optional<LoopCurve>& road_curve() const { return road_; }

  // Directions, wavelengths and phases of the waves, and the humps' places (the manifest's
  // record).
  nlohmann::json waves_json() const;
  nlohmann::json bumps_json() const;

 private:
  template <class T>
  T hills(const T& x, const T& y) const;
  // The height of the hills at (x, y), as hills() gives it, and their gradient (gx, gy).
  template <class T>
  T hills_with_gradient(const T& x, const T& y, T& gx, T& gy) const;
  // The hump under u as jets: its height and its slope d(height)/du.
  void bump_jets(double u, PathJet& height, PathJet& slope) const;

  struct Wave {
    Eigen::Vector2d k;     // rad/m, along the wave's direction
    double phase = 0;      // rad
    double sin_phase = 0;  // sin(phase): the wave's height at the origin, subtracted
  };
  TerrainEffects effects_;
  std::array<Wave, 3> waves_;
  std::optional<LoopCurve> road_;
  std::vector<Bump> bumps_;
};

// Whether a preset's ground can take the terrain: a campus without corridors, without the
// street of identical facades and without its own ground slope (the road presets).
bool terrain_applies(const SimPreset& preset);

// The terrain a preset is driven on: null when the effects are all 0 or the preset's
// ground cannot take them (terrain_applies).
// The waves are drawn from the preset's seed.
std::shared_ptr<const Terrain> make_terrain(const TerrainEffects& effects, const SimPreset& preset);

// The manifest's record of the terrain that was driven: whether it applied, the waves,
// and the road's height range, steepest grade and cross slope over one loop.
nlohmann::json terrain_truth_json(const Terrain* terrain, const Trajectory& trajectory);

}  // namespace rmgs::sim
