#include "frontend/lidar/voxel_map_config.hpp"

#include <stdexcept>
#include <string>

namespace rmgs::frontend {

void validate(const VoxelMapConfig& c) {
  const auto bad = [](const std::string& what) {
    throw std::invalid_argument("VoxelMapConfig: " + what);
  };
  if (!(c.voxel_size_m >= 0.01 && c.voxel_size_m <= 100)) bad("voxel_size_m not in [0.01, 100]");
  if (c.max_layer < 0 || c.max_layer > 6) bad("max_layer not in [0, 6]");
  if (c.layer_init_points.empty()) bad("layer_init_points is empty");
  for (int v : c.layer_init_points)
    if (v < 3 || v > c.max_points) bad("layer_init_points entries must be in [3, max_points]");
  if (c.max_points < 3 || c.max_points > 100000) bad("max_points not in [3, 100000]");
  if (!(c.min_eigen_value > 0 && c.min_eigen_value <= 1)) bad("min_eigen_value not in (0, 1]");
  if (c.refit_every < 1) bad("refit_every < 1");
  if (!(c.sigma_num > 0 && c.sigma_num <= 100)) bad("sigma_num not in (0, 100]");
  if (!(c.half_map_size_m > 0)) bad("half_map_size_m must be > 0");
  if (!(c.sliding_threshold_m >= 0)) bad("sliding_threshold_m must be >= 0");
  if (c.max_voxels < 0) bad("max_voxels < 0");
  validate(c.free_space);
}

VoxelMapConfig parse_voxel_map_config(const core::ConfigNode& s) {
  VoxelMapConfig c;
  c.voxel_size_m = s.get_in_range<double>("voxel_size_m", c.voxel_size_m, 0.01, 100.0);
  c.max_layer = s.get_in_range<int>("max_layer", c.max_layer, 0, 6);
  c.max_points = s.get_in_range<int>("max_points", c.max_points, 3, 100000);
  if (s.has("layer_init_points")) {
    c.layer_init_points = s.get<std::vector<int>>("layer_init_points");
    if (c.layer_init_points.empty()) s.fail("layer_init_points", "must not be empty");
    for (int v : c.layer_init_points)
      if (v < 3 || v > c.max_points)
        s.fail("layer_init_points", "entries must be in [3, max_points]");
  }
  c.min_eigen_value = s.get_in_range<double>("min_eigen_value", c.min_eigen_value, 1e-12, 1.0);
  c.refit_every = s.get_in_range<int>("refit_every", c.refit_every, 1, 100000);
  c.sigma_num = s.get_in_range<double>("sigma_num", c.sigma_num, 1e-3, 100.0);
  c.sliding_enabled = s.get_or<bool>("sliding_enabled", c.sliding_enabled);
  c.half_map_size_m = s.get_in_range<double>("half_map_size_m", c.half_map_size_m, 1e-3, 1e7);
  c.sliding_threshold_m =
      s.get_in_range<double>("sliding_threshold_m", c.sliding_threshold_m, 0.0, 1e7);
  c.max_voxels = s.get_in_range<std::int64_t>("max_voxels", c.max_voxels, 0, 1'000'000'000);
  if (auto n = s.optional_child("free_space")) c.free_space = parse_free_space_config(*n);
  s.check_no_unknown_keys();
  return c;
}

}  // namespace rmgs::frontend
