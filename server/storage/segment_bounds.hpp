// The bounding box a segment contributes to its map's bounds (MapInfo::bounds): the box of
// the Gaussians' means within kBoundsReachM of the segment's median mean (per axis). The
// mapper's sky shell sits 500 m from the cameras and can be a fifth of a segment's
// Gaussians; a plain box would then report ±500 m for every map, which says nothing about
// the area mapped. When no mean is that close to the median (scattered clusters), the
// plain box of all means.
#pragma once

#include <optional>

#include "core/so3.hpp"
#include "map/gaussians.hpp"

namespace rmgs::storage {

// Chosen: beyond the useful range of the LiDARs we map with, inside the sky shell's radius.
constexpr double kBoundsReachM = 250.0;

struct Box {
  core::Vec3 min = core::Vec3::Zero(), max = core::Vec3::Zero();  // world frame, metres
};

// nullopt for no Gaussians (or none with finite means).
std::optional<Box> segment_bounds(const map::Gaussians& g);

// The box around both (either may be absent).
std::optional<Box> merge(const std::optional<Box>& a, const std::optional<Box>& b);

}  // namespace rmgs::storage
