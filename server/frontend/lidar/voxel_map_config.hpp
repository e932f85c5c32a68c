// Settings of the voxel map of planes (VoxelMap / FAST-LIVO2), with FAST-LIVO2's Avia values
// (PAPER.md, "Facts from FAST-LIVO2's Avia configuration") as defaults.
#pragma once

#include <cstdint>
#include <vector>

#include "core/config_node.hpp"
#include "frontend/lidar/free_space.hpp"

namespace rmgs::frontend {

struct VoxelMapConfig {
  double voxel_size_m = 0.5;  // FAST-LIVO2 Avia lio.voxel_size (PAPER.md: 0.5 m)
  int max_layer = 2;          // FAST-LIVO2 Avia lio.max_layer; layers 0 (voxel) .. max_layer
  // Points a node at layer l needs before its first fit; the last entry serves deeper layers.
  std::vector<int> layer_init_points = {5, 5, 5};  // FAST-LIVO2 Avia lio.layer_init_num (5)
  int max_points = 50;              // FAST-LIVO2 Avia lio.max_points_num: then the node is frozen
  double min_eigen_value = 0.0025;  // FAST-LIVO2 Avia lio.min_eigen_value: planar if λ_min <
  int refit_every = 5;     // FAST-LIVO2 VoxelOctoTree update_size_threshold_ (refit per 5 points)
  double sigma_num = 3.0;  // VoxelMap/FAST-LIVO2 sigma_num: accept |r| < 3·sqrt(sigma_l)
  // Map sliding (FAST-LIVO2 local_map): when the position moved by ≥ sliding_threshold_m since
  // the last slide, voxels whose centre is more than half_map_size_m from it along any axis
  // are dropped. FAST-LIVO2 ships it off (map_sliding_en: false); on here to bound memory.
  bool sliding_enabled = true;
  double half_map_size_m = 100.0;    // FAST-LIVO2 local_map.half_map_size (100)
  double sliding_threshold_m = 8.0;  // FAST-LIVO2 local_map.sliding_thresh (8)
  // Hard cap on voxels (0: none). Past it, update() evicts the voxels farthest from the last
  // slide position down to 95% of the cap. Not in FAST-LIVO2; a memory bound of this project.
  std::int64_t max_voxels = 0;
  // Planes of moving objects leave the map when later beams see through them (free_space.hpp).
  FreeSpaceConfig free_space;
};

// Throws std::invalid_argument naming the first field out of its range.
void validate(const VoxelMapConfig& config);

// Reads a `voxel_map` section: voxel_size_m, max_layer, layer_init_points (list, one per layer
// or shorter), max_points, min_eigen_value, refit_every, sigma_num, sliding_enabled,
// half_map_size_m, sliding_threshold_m, max_voxels and a `free_space` sub-section. Absent keys keep
// the defaults; unknown keys and out-of-range values are core::ConfigError naming the key and file.
VoxelMapConfig parse_voxel_map_config(const core::ConfigNode& section);

}  // namespace rmgs::frontend
