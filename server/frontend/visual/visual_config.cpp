#include "frontend/visual/visual_config.hpp"

#include <stdexcept>
#include <string>
#include <type_traits>

namespace rmgs::frontend {
namespace {

// Calls f(key, field, lo, hi) for every numeric field with its admissible range, so that
// validate() and parse_visual_config() cannot disagree.
template <class Config, class F>
void for_each_numeric(Config& c, F&& f) {
  f("pyramid_levels", c.pyramid_levels, 1, kMaxPyramidLevels);
  f("max_iterations", c.max_iterations, 1, 100);
  f("img_point_cov", c.img_point_cov, 1e-6, 1e8);
  f("outlier_threshold", c.outlier_threshold, 1e-6, 1e9);
  f("huber_threshold", c.huber_threshold, 1.0, 1e6);
  f("huber_scale", c.huber_scale, 0.1, 1e3);
  f("converge_rot_rad", c.converge_rot_rad, 0.0, 1.0);
  f("converge_pos_m", c.converge_pos_m, 0.0, 10.0);
  f("converge_expo", c.converge_expo, 0.0, 1.0);
  f("min_points", c.min_points, 1, 1000000);
  f("max_correction_m", c.max_correction_m, 1e-6, 1e3);
  f("max_correction_deg", c.max_correction_deg, 1e-6, 180.0);
  f("max_correction_nis", c.max_correction_nis, 0.0, 1e9);
  f("min_depth_m", c.min_depth_m, 1e-6, 1e3);
  f("occlusion_margin_m", c.occlusion_margin_m, 0.0, 1e3);
  f("grid_cell_px", c.grid_cell_px, 8, 1000);
  f("max_map_points", c.max_map_points, 1, 10000000);
  f("max_new_points_per_frame", c.max_new_points_per_frame, 0, 1000000);
  f("min_shi_tomasi", c.min_shi_tomasi, 0.0, 1e9);
  f("max_consecutive_outliers", c.max_consecutive_outliers, 1, 1000000);
  f("depth_edge_ratio", c.depth_edge_ratio, 0.0, 1e3);
  f("refresh_depth_ratio", c.refresh_depth_ratio, 1.0, 100.0);
  f("refresh_angle_deg", c.refresh_angle_deg, 0.0, 180.0);
}

}  // namespace

void validate(const VisualConfig& config) {
  for_each_numeric(config, [](const char* key, const auto& v, auto lo, auto hi) {
    using T = std::decay_t<decltype(v)>;
    if (!(v >= static_cast<T>(lo) && v <= static_cast<T>(hi)))
      throw std::invalid_argument(std::string("VisualConfig: ") + key + " not in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
  });
  validate(config.calibration);
}

VisualConfig parse_visual_config(const core::ConfigNode& s) {
  VisualConfig c;
  for_each_numeric(c, [&](const char* key, auto& v, auto lo, auto hi) {
    using T = std::decay_t<decltype(v)>;
    v = s.get_in_range<T>(key, v, static_cast<T>(lo), static_cast<T>(hi));
  });
  c.estimate_exposure = s.get_or<bool>("estimate_exposure", c.estimate_exposure);
  if (auto n = s.optional_child("calibration")) c.calibration = parse_camera_calibration_config(*n);
  s.check_no_unknown_keys();
  return c;
}

}  // namespace rmgs::frontend
