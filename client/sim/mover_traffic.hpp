// Who moves in the simulated campus (issue 19, "a world that moves"): pedestrians walking
// along the kerbs, pedestrians crossing the road ahead of the rig, oncoming cars, and cars
// parked along the kerb that change from lap to lap and from session to session. Each is
// its own realism effect (realism.hpp: pedestrians, traffic, parked_cars); all zero (the
// default) is a world without movers.
//
// Where they go, in the road's frame (RoadCenterline: arc length s, lateral offset, + left;
// the rig drives on the centreline in +s):
//   pedestrians   on the kerb line, lateral ±(half width + 0.1 m), either direction
//   crossings     across the road at an arc s, finishing max(1.5 s, 4 m / rig speed) before
//                 the rig passes s; 5 s along one kerb before and along the other after
//                 (they appear and vanish there)
//   traffic       the left lane, lateral + half width / 2, driving in -s (oncoming), all at
//                 one speed so they never overlap
//   parked cars   on the road inside the right kerb, lateral -(half width - 1.2 m), in bays
//                 7 m apart; each bay holds a car or not per lap and session, and changes
//                 while the rig is on the far side of the loop (half a lap away)
// Cars (moving and parked) need a road half width >= 3 m (not on small_loop's footpath).
// Nothing is placed in or within 1 m of a corridor.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/movers.hpp"
#include "sim/scene.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

struct MoverEffects {
  double pedestrians_per_100m = 0;  // walkers on the kerbs, per 100 m of road
  double crossings_per_100m = 0;    // road crossings per 100 m of road and lap
  double pedestrian_speed_mps = 0;  // mean walking speed (each walker ±20 %)
  double cars_per_100m = 0;         // oncoming cars per 100 m of road (at most 12)
  double car_speed_mps = 0;
  double parked_cars_per_100m = 0;  // mean parked cars per 100 m of kerb (at most 14)
  // The recording session (a whole number): the parked cars are drawn from (seed, session),
  // so two sessions of one preset see the same campus with other cars parked.
  double session = 0;
};

// Throws core::InputError on a value out of its range (negative, non-finite, a density
// with no speed, more cars than fit, a session that is not a whole number).
void validate_mover_effects(const MoverEffects& effects);
bool any_movers(const MoverEffects& effects);

// The movers of a world: deterministic in (effects, layout, trajectory, seed). Tracks are
// sampled every 0.1 s over [0, duration_s + 0.5]. Validates effects first.
std::vector<Mover> make_movers(const MoverEffects& effects, const CampusLayout& layout,
                               const Trajectory& trajectory, double duration_s, std::uint64_t seed);

// The trajectory time at which the rig has travelled `loops` loops (path parameter u),
// in [0, t_end]: 0 for loops <= 0, t_end when it never gets that far.
double time_at_loops(const Trajectory& trajectory, double loops, double t_end);

}  // namespace rmgs::sim
