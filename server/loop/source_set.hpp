// The source set of a loop query (PAPER.md Sec. III-D): the Gaussians of the current
// loopframe's segment, under its corrected pose (they are in the map's world frame as the
// optimizer holds them), near the segment's keyframes; and a voxel thinning of any index
// set, so registration cost follows the scene's extent, not the map's density.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "map/gaussians.hpp"
#include "map/keyframe.hpp"

namespace rmgs::loop {

// Indices of the Gaussians tagged `segment` (segment_ids: one per Gaussian) whose mean is
// within max_distance_m of some keyframe's camera centre (the sky shell, hundreds of metres
// out, stays out). No keyframes: every Gaussian of the segment. Throws std::invalid_argument
// when segment_ids does not match the Gaussians.
std::vector<std::size_t> segment_source_set(const map::Gaussians& g,
                                            const std::vector<std::uint32_t>& segment_ids,
                                            std::uint32_t segment,
                                            const std::vector<map::Keyframe>& keyframes,
                                            double max_distance_m);

// Indices of all of `g` within max_distance_m of some keyframe's camera centre (no
// keyframes: all): a source given apart from the map (the segment as initialized).
std::vector<std::size_t> near_keyframes(const map::Gaussians& g,
                                        const std::vector<map::Keyframe>& keyframes,
                                        double max_distance_m);

// The first index (in the given order) of each cubic voxel of edge voxel_m (> 0) that the
// means of g[indices] fall in: deterministic, order kept.
std::vector<std::size_t> thin_by_voxel(const map::Gaussians& g,
                                       const std::vector<std::size_t>& indices, double voxel_m);

}  // namespace rmgs::loop
