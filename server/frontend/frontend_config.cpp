#include "frontend/frontend_config.hpp"

#include "core/error.hpp"

namespace rmgs::frontend {

FrontendMode parse_frontend_mode(const std::string& s) {
  if (s == "lio") return FrontendMode::kLio;
  if (s == "livo") return FrontendMode::kLivo;
  throw core::ConfigError("front-end mode '" + s + "' is not one of lio, livo");
}

const char* to_string(FrontendMode m) {
  return m == FrontendMode::kLio ? "lio" : "livo";
}

FrontendConfig parse_frontend_config(const core::ConfigNode& s) {
  FrontendConfig c;
  c.mode = parse_frontend_mode(s.get_choice("mode", "livo", {"lio", "livo"}));
  c.camera_timeout_s = s.get_in_range<double>("camera_timeout_s", c.camera_timeout_s, 0.01, 10.0);
  c.max_speed_mps = s.get_in_range<double>("max_speed_mps", c.max_speed_mps, 0.1, 1000.0);
  c.max_position_std_m =
      s.get_in_range<double>("max_position_std_m", c.max_position_std_m, 0.01, 1e4);
  c.max_velocity_mismatch_mps =
      s.get_in_range<double>("max_velocity_mismatch_mps", c.max_velocity_mismatch_mps, 0.01, 1e3);
  c.recovery_rot_var = s.get_in_range<double>("recovery_rot_var", c.recovery_rot_var, 0.0, 10.0);
  c.recovery_pos_var = s.get_in_range<double>("recovery_pos_var", c.recovery_pos_var, 0.0, 1e4);
  c.recovery_vel_var = s.get_in_range<double>("recovery_vel_var", c.recovery_vel_var, 0.0, 1e4);
  c.color_occlusion_m =
      s.get_in_range<double>("color_occlusion_m", c.color_occlusion_m, 0.0, 100.0);
  if (auto n = s.optional_child("imu_init")) c.imu_init = parse_imu_init_config(*n);
  if (auto n = s.optional_child("propagation")) c.propagation = parse_propagation_settings(*n);
  if (auto n = s.optional_child("voxel_map")) c.voxel_map = parse_voxel_map_config(*n);
  if (auto n = s.optional_child("lio")) c.lio = parse_lio_update_config(*n);
  if (auto n = s.optional_child("visual")) c.visual = parse_visual_config(*n);
  s.check_no_unknown_keys();
  return c;
}

}  // namespace rmgs::frontend
