// Procedural surface textures: albedo and LiDAR reflectivity as deterministic functions of
// (material, texture coordinates, normal). No image files. Footprint-aware: detail finer
// than the pixel footprint fades to its mean, a cheap texture antialiasing for the camera.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "sim/scene.hpp"

namespace rmgs::sim {

struct SurfaceSample {
  Eigen::Vector3f albedo{0.5f, 0.5f, 0.5f};  // linear RGB [0,1]
  float reflectivity = 0.5f;                 // LiDAR reflectivity [0,1]
};

// uv: texture coordinates in metres (see Scene::uvs); normal: unit world normal (either
// side); footprint: surface size of one pixel in metres (0 = full detail, e.g. LiDAR).
SurfaceSample sample_surface(const Material& material, const Eigen::Vector2f& uv,
                             const Eigen::Vector3f& normal, float footprint);

// Smooth value noise in [0, 1] on the integer lattice (cubic interpolation).
float value_noise(float x, float y, std::uint32_t seed);
// Sum of `octaves` value-noise octaves, the first of `wavelength` metres, each half the
// previous; octaves with wavelength below ~2 footprints fade to 0.5. Result in [0, 1].
float fbm(const Eigen::Vector2f& p, float wavelength, int octaves, std::uint32_t seed,
          float footprint);
// A uniform value in [0, 1) for an integer cell (per-brick, per-window variation).
float cell_hash01(std::int32_t x, std::int32_t y, std::uint32_t seed);

}  // namespace rmgs::sim
