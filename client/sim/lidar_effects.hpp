// What a real Livox-class LiDAR adds to ideal ranges (issue 19). All zero (the default) is
// the ideal sensor: the scans are exactly those of a model without this struct.
#pragma once

namespace rmgs::sim {

struct LidarEffects {
  // Mixed points at depth edges: a beam of this divergence (full angle, deg; Avia
  // 0.28° × 0.03°, the larger axis here) that straddles a depth edge returns a range between
  // the two surfaces. 0: a beam is a ray.
  double beam_divergence_deg = 0;
  // Intensity-dependent range bias: a return of reflectivity 0 reads this many metres long,
  // falling linearly to 0 at reflectivity 100 (walk error of the timing discriminator).
  double dark_range_bias_m = 0;
  // Blooming: around a retro-reflector (reflectivity ≥ 150: signs, markings) beams within
  // this angle, deg, return from the reflector's range. 0: none.
  double blooming_radius_deg = 0;
  // Spurious near returns (dust, rain): points per scan at uniform random directions and
  // ranges in [min_range_m, spurious_max_range_m]. 0: none.
  double spurious_points_per_scan = 0;
  double spurious_max_range_m = 0;
  // The carrier's own body in the field of view: beams with elevation below
  // body_max_elevation_deg and |azimuth| below body_half_azimuth_deg return from
  // body_range_m. body_range_m 0: no body.
  double body_max_elevation_deg = 0;
  double body_half_azimuth_deg = 0;
  double body_range_m = 0;
};

}  // namespace rmgs::sim
