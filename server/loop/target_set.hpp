// The loop-closure target set (PAPER.md Sec. III-D): the Gaussians of the global map inside
// the frusta of the keyframes K_j around a historical loopframe j, within d_max of a
// keyframe position, excluding the source set (the current loopframe's segment).
//
// A Gaussian is tested by its mean (world frame, metres) against each view: it is kept if,
// for at least one view, its camera-frame depth z (OpenCV camera: x right, y down,
// z forward) exceeds the near plane, its pinhole projection u = fx x/z + cx, v = fy y/z + cy
// falls inside the image widened by `margin_px` on every side (−margin <= u < width + margin,
// likewise v; pixel centres at integer + 0.5, as in the rasterizer), and its Euclidean
// distance to that view's camera centre is at most d_max.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/se3.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"

namespace rmgs::loop {

// Pinhole intrinsics of the undistorted keyframe images, in pixels (keyframes carry none).
struct PinholeIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

// One keyframe's viewing frustum: what target_set needs of a keyframe.
struct FrustumView {
  core::SE3 T_world_camera;
  int width = 0, height = 0;  // pixels
  PinholeIntrinsics intrinsics;
};

FrustumView frustum_view(const map::Keyframe& keyframe, const PinholeIntrinsics& intrinsics);

struct TargetSetConfig {
  // d_max (metres): the paper gives no value; the LoopCloser's config sets it.
  double d_max_m = 20.0;
  // Nearer Gaussians fill a view with a few huge splats, useless for registration; INRIA
  // 3DGS culls at z <= 0.2 m.
  double near_m = 0.2;
  double margin_px = 0.0;  // > 0 widens, < 0 shrinks the image bounds
  // Throws std::invalid_argument naming the field: d_max_m or near_m <= 0 or not finite,
  // margin_px not finite. (A margin that shrinks a view to nothing just selects nothing.)
  void validate() const;
};

// Which segments' Gaussians may be in a target set: those in `only` (empty: every segment),
// less those in `excluded`.
struct SegmentFilter {
  std::vector<std::uint32_t> only;
  std::vector<std::uint32_t> excluded;
};

// Indices (ascending) of the Gaussians of `gaussians` inside at least one view (see the top
// of this file) whose segment_ids[i] passes `segments`. segment_ids has one
// entry per Gaussian (as MapActor::segment_ids_now() returns it). Parallel (TBB) over the
// Gaussians. Throws std::invalid_argument naming what: segment_ids.size() !=
// gaussians.size(), a view with a non-positive size, non-positive or non-finite focal
// lengths, a non-finite principal point or pose, or an invalid config. No views or no
// Gaussians: an empty result.
std::vector<std::size_t> target_set(const map::Gaussians& gaussians,
                                    const std::vector<std::uint32_t>& segment_ids,
                                    const std::vector<FrustumView>& views,
                                    const SegmentFilter& segments,
                                    const TargetSetConfig& config = {});

// The same with the views of `keyframes` (only poses and sizes are read), all with the same
// intrinsics.
std::vector<std::size_t> target_set(const map::Gaussians& gaussians,
                                    const std::vector<std::uint32_t>& segment_ids,
                                    const std::vector<map::Keyframe>& keyframes,
                                    const PinholeIntrinsics& intrinsics,
                                    const SegmentFilter& segments,
                                    const TargetSetConfig& config = {});

// The keyframes K_j around loopframe `loopframe_id`: the positions in `keyframes` of the
// (at most) max_count keyframes whose camera centres are nearest to the loopframe's, the
// loopframe itself first, then by distance (ties by id), only those within radius_m
// (radius_m <= 0: no limit; max_count == 0: no limit). Held-out keyframes are views of the
// map like any other and are included. Unknown loopframe id: std::invalid_argument.
struct KeyframeNeighbourhood {
  std::size_t max_count = 10;
  double radius_m = 0.0;
};
std::vector<std::size_t> select_keyframes_around(const std::vector<map::Keyframe>& keyframes,
                                                 std::uint64_t loopframe_id,
                                                 const KeyframeNeighbourhood& neighbourhood = {});

}  // namespace rmgs::loop
