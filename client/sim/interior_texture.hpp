// Procedural textures of indoor surfaces (SurfaceKind::kInterior), for the corridor: a
// strongly textured camera image on geometrically featureless walls, floor and ceiling.
// The style is pattern_seed % 3:
//   0 wall:    tiled dado, a coloured band, painted plaster with stains and a row of
//              posters (colour blocks, text lines, photo-like noise); uv = (along, z)
//   1 floor:   0.6 m terrazzo tiles with grout lines, speckle and scuffs; uv = (x, y)
//   2 ceiling: 0.6 m acoustic panels on a T-bar grid with light panels; uv = (x, y)
#pragma once

#include <Eigen/Core>

#include "sim/procedural_texture.hpp"
#include "sim/scene.hpp"

namespace rmgs::sim {

inline constexpr std::uint32_t kInteriorWall = 0, kInteriorFloor = 1, kInteriorCeiling = 2;

// footprint: surface size of one pixel in metres (0 = full detail).
SurfaceSample interior_surface(const Material& material, const Eigen::Vector2f& uv,
                               const Eigen::Vector3f& normal, float footprint);

}  // namespace rmgs::sim
