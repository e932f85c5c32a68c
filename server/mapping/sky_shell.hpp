// Sky Gaussians: what a LiDAR never returns from (sky, far background) still fills the
// camera images, and a map without it renders those pixels as the background colour, which
// dominates the photometric error of outdoor views. The paper's cascade only initializes
// LiDAR points, so this is ours: for each training keyframe, pixels with no LiDAR return
// within `clear_radius_px` get Gaussians on a shell of radius `radius_m` around the camera
// centre along their rays, coloured by the pixel, isotropic, sized to the pixel stride so
// neighbours overlap. A direction already covered by the shell (a sky Gaussian within one
// stride's spacing, via its own ProximityIndex) gets none, so the shell does not thicken as
// keyframes repeat the same sky. The optimizer then refines them like any Gaussian.
//
// Limits: a surface closer than the LiDAR's blind range or darker than its detection
// threshold also looks like sky; clear_radius_px must bridge the gaps of one frame's scan
// pattern in the depth image, or the shell leaks through the LiDAR's own gaps (it is then
// hidden behind the surface Gaussians, costing only memory).
#pragma once

#include <cstdint>

#include "core/config_node.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"
#include "mapping/insertion.hpp"
#include "mapping/map_actor.hpp"

namespace rmgs::mapping {

struct SkyShellConfig {
  bool enabled = true;
  // Chosen: half the renderer's default far plane (1000 m), beyond any LiDAR's range here.
  double radius_m = 500.0;
  int stride_px = 4;          // chosen: one Gaussian per 4 × 4 training pixels
  int clear_radius_px = 6;    // chosen: bridges a 10 Hz Avia frame's gaps at 320 × 256
  double opacity = 0.9;       // chosen: nearly opaque, the sky hides the background colour
  double size_factor = 0.75;  // σ = size_factor × the stride's footprint: neighbours overlap

  void check() const;  // std::invalid_argument naming the bad value
};

// Keys enabled, radius_m [1, 1e5], stride_px [1, 64], clear_radius_px [0, 64],
// opacity [0.01, 0.999], size_factor [0.1, 4]; unknown keys are a core::ConfigError.
SkyShellConfig parse_sky_shell_config(const core::ConfigNode& section);

// The sky Gaussians of one keyframe (its image and depth at the intrinsics' resolution).
// Empty when the keyframe has no depth image (nothing says where the LiDAR saw nothing).
// Their means join `shell` (whose radius should be sky_spacing_m(config, intrinsics)) once
// the keyframe is done: only earlier keyframes' shell Gaussians suppress a sample.
map::Gaussians sky_gaussians(const map::Keyframe& k, const CameraIntrinsics& intrinsics,
                             const SkyShellConfig& config, int sh_degree, ProximityIndex& shell);

// The spacing of neighbouring shell Gaussians: radius_m × stride_px / f, f = (fx + fy) / 2.
double sky_spacing_m(const SkyShellConfig& config, const CameraIntrinsics& intrinsics);

}  // namespace rmgs::mapping
