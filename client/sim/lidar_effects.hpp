// What a real Livox-class LiDAR adds to ideal ranges (issue 19). All zero (the default) is
// the ideal sensor: the scans are exactly those of a model without this struct.
//
// The functions below apply them; LidarModel (lidar_model.cpp) calls them, and only for the
// effects that are on, so an all-zero struct takes exactly the ideal path and draws nothing.
// Directions "_l" are unit vectors in the LiDAR frame L (x forward, y left, z up); rays,
// axes and hits are in the scene frame, as RayCaster's. Ranges in metres, reflectivities
// on Livox's 0..255 scale (0..150 diffuse 0..100 %, 151..255 retro-reflective).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace rmgs::sim {

struct Hit;
struct Material;
struct Ray;
class RayCaster;  // sim/ray_caster.hpp

struct LidarEffects {
  // Mixed points at depth edges: a beam of this divergence (full angle, deg; Avia
  // 0.28° × 0.03°, the larger axis here) that straddles a depth edge returns a range between
  // the two surfaces. 0: a beam is a ray.
  double beam_divergence_deg = 0;
  // Intensity-dependent range bias: a return of reflectivity 0 reads this many metres long,
  // falling linearly to 0 at reflectivity 100 (walk error of the timing discriminator).
  double dark_range_bias_m = 0;
  // Blooming: around a retro-reflector (reported reflectivity ≥ 151: road signs, lane
  // markings, pole bands, retro-reflective only while this is on) beams within this angle,
  // deg, return from the reflector's range. 0: none.
  double blooming_radius_deg = 0;
  // Spurious near returns (dust, rain): points per scan (mean; at uniform random shots)
  // at ranges uniform in [min_range_m, spurious_max_range_m], hidden behind any nearer
  // surface. 0: none.
  double spurious_points_per_scan = 0;
  double spurious_max_range_m = 0;
  // The carrier's own body in the field of view: beams with elevation below
  // body_max_elevation_deg and |azimuth| below body_half_azimuth_deg return from
  // body_range_m (with range noise), reflectivity kBodyReflectivity. body_range_m 0: no body.
  double body_max_elevation_deg = 0;
  double body_half_azimuth_deg = 0;
  double body_range_m = 0;
};

// Throws core::InputError on a value out of its range (negative, non-finite, a spurious
// range band that ends before min_range_m, more spurious points than shots).
void validate_lidar_effects(const LidarEffects& effects, double min_range_m, int points_per_scan);

// --- Mixed points at depth edges ---
// The beam's larger divergence axis: Avia's 0.28° is vertical, so the unit vector, orthogonal
// to direction_l, towards increasing elevation.
Eigen::Vector3d elevation_axis(const Eigen::Vector3d& direction_l);
// Footprint sub-rays sample the beam at ±0.2 and ±0.4 of divergence_deg along axes[i] (the
// elevation axis in the scene frame). Where a sub-ray hits more than 5 cm off the plane of
// the centre hit (a depth edge), hits[i].distance becomes the mean range of the hitting
// samples (centre included): each sample stands for a fifth of the footprint. Elsewhere
// hits are unchanged. Cost: 2 extra rays per beam, 2 more at edges only.
void mix_depth_edges(const RayCaster& caster, double divergence_deg, const Ray* rays,
                     const Eigen::Vector3f* axes, std::size_t n, Hit* hits);

// --- Intensity-dependent range bias ---
// Metres added to the range of a return of this (noise-free) reflectivity.
double dark_range_bias(const LidarEffects& effects, double reflectivity);

// --- Blooming ---
// Retro-reflective surfaces of the procedural campus (sim/procedural_texture.cpp): road
// signs, lane markings and the white bands of poles. rho: the hit's reflectivity [0,1].
// Only consulted while blooming is on, so ideal scans keep their diffuse reflectivities.
bool is_retro_reflector(const Material& material, float rho);
// A retro-reflector's reported reflectivity, 151..255, from rho·sqrt(cos incidence).
double retro_reflectivity(double rho_sqrt_cos);

struct BloomShot {
  Eigen::Vector3d direction_l;
  bool returned = false;
  bool retro = false;  // a return from a retro-reflector
  double range = 0;    // of a return
  double reflectivity = 0;
};
struct Bloom {
  std::size_t shot = 0;  // index into the scan's shots
  double range = 0;      // the reflector's
  double reflectivity = 0;
};
// The shots within blooming_radius_deg of a retro-reflector return (by angle between the
// shots' directions) that have no return or one beyond the reflector: they return from the
// nearest (in angle) reflector's range, with a fifth of its reflectivity falling to 0 at
// the radius. Retro shots themselves are never listed.
std::vector<Bloom> blooming(const LidarEffects& effects, const std::vector<BloomShot>& shots);

// --- The carrier's body ---
bool in_body(const LidarEffects& effects, const Eigen::Vector3d& direction_l);
inline constexpr double kBodyReflectivity = 10;  // dark plastic, matt paint

// --- Spurious near returns ---
// Per shot, from the shot's own counter-based key (the scan's stream): with probability
// spurious_points_per_scan / points_per_scan the shot has a dust return, at the returned
// range, uniform in [min_range_m, spurious_max_range_m]; otherwise a negative value.
double spurious_range(const LidarEffects& effects, double min_range_m, int points_per_scan,
                      std::uint64_t key);
// Dust and drops reflect little: 2..10.
double spurious_reflectivity(std::uint64_t key);

}  // namespace rmgs::sim
