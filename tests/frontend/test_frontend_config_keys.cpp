// Every key of the `frontend:` section (config/frontend.yaml) changes its typed field and the
// configuration the Estimator runs with; every key of the shipped file is in the table.
#include <gtest/gtest.h>

#include <functional>
#include <set>

#include "../config_key_table.hpp"
#include "core/config_node.hpp"
#include "frontend/estimator.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::frontend {
namespace {

using rmgs_config_test::leaf_keys;
using rmgs_config_test::pyyaml_rewrite;
using rmgs_config_test::read_file;
using rmgs_config_test::with_key;

const std::string kFrontendYaml = std::string(RMGS_SOURCE_DIR) + "/config/frontend.yaml";
const std::string kAviaRig = std::string(RMGS_SOURCE_DIR) + "/config/sensors/avia_livo2.yaml";

struct KeyCase {
  std::string key;    // under frontend:
  std::string value;  // YAML text, not the shipped value
  double want;        // the field's value read back
  std::function<double(const FrontendConfig&)> field;
  // What the Estimator runs with; empty: `field` of Estimator::config().
  std::function<double(const Estimator&)> consumer = {};
};

#define NUM(key, v, member)                                                      \
  KeyCase {                                                                      \
    key, #v, double(v), [](const FrontendConfig& c) { return double(c.member); } \
  }
std::vector<KeyCase> frontend_keys() {
  std::vector<KeyCase> k = {
      {"mode", "lio", 1.0,
       [](const FrontendConfig& c) { return double(c.mode == FrontendMode::kLio); }},
      NUM("camera_timeout_s", 0.5, camera_timeout_s),
      NUM("max_speed_mps", 20.0, max_speed_mps),
      NUM("max_position_std_m", 5.0, max_position_std_m),
      NUM("max_velocity_mismatch_mps", 3.0, max_velocity_mismatch_mps),
      NUM("recovery_rot_var", 0.02, recovery_rot_var),
      NUM("recovery_pos_var", 2.0, recovery_pos_var),
      NUM("recovery_vel_var", 3.0, recovery_vel_var),
      NUM("color_occlusion_m", 0.4, color_occlusion_m),
      NUM("imu_init.window_samples", 150, imu_init.window_samples),
      NUM("imu_init.max_gyro_norm", 0.2, imu_init.max_gyro_norm),
      NUM("imu_init.max_accel_std", 0.3, imu_init.max_accel_std),
      NUM("imu_init.static_block_s", 0.125, imu_init.static_block_s),
      NUM("imu_init.max_gravity_deviation", 0.6, imu_init.max_gravity_deviation),
      NUM("imu_init.timeout_s", 6.0, imu_init.timeout_s),
      NUM("imu_init.init_cov_rot", 2e-4, imu_init.init_cov_rot),
      NUM("imu_init.init_cov_pos", 2e-6, imu_init.init_cov_pos),
      NUM("imu_init.init_cov_vel", 2e-4, imu_init.init_cov_vel),
      NUM("imu_init.init_cov_gyro_bias", 2e-4, imu_init.init_cov_gyro_bias),
      NUM("imu_init.init_cov_accel_bias", 2e-2, imu_init.init_cov_accel_bias),
      NUM("imu_init.init_cov_gravity", 2e-4, imu_init.init_cov_gravity),
      NUM("imu_init.init_cov_inv_exposure", 2e-4, imu_init.init_cov_inv_exposure),
      {"propagation.acc_cov", "0.7", 0.7,
       [](const FrontendConfig& c) { return c.propagation.acc_cov.value_or(-1); },
       [](const Estimator& e) { return e.propagation_config().acc_cov; }},
      {"propagation.gyr_cov", "0.4", 0.4,
       [](const FrontendConfig& c) { return c.propagation.gyr_cov.value_or(-1); },
       [](const Estimator& e) { return e.propagation_config().gyr_cov; }},
      {"propagation.b_acc_cov", "0.002", 0.002,
       [](const FrontendConfig& c) { return c.propagation.b_acc_cov.value_or(-1); },
       [](const Estimator& e) { return e.propagation_config().b_acc_cov; }},
      {"propagation.b_gyr_cov", "0.003", 0.003,
       [](const FrontendConfig& c) { return c.propagation.b_gyr_cov.value_or(-1); },
       [](const Estimator& e) { return e.propagation_config().b_gyr_cov; }},
      {"propagation.inv_expo_cov", "0.3", 0.3,
       [](const FrontendConfig& c) { return c.propagation.inv_expo_cov; },
       [](const Estimator& e) { return e.propagation_config().inv_expo_cov; }},
      {"propagation.max_gap_s", "0.2", 0.2,
       [](const FrontendConfig& c) { return c.propagation.max_gap_s; },
       [](const Estimator& e) { return e.propagation_config().max_gap_s; }},
      NUM("voxel_map.voxel_size_m", 0.4, voxel_map.voxel_size_m),
      NUM("voxel_map.max_layer", 3, voxel_map.max_layer),
      {"voxel_map.layer_init_points", "[5, 6, 5, 5]", 6.0,
       [](const FrontendConfig& c) { return double(c.voxel_map.layer_init_points.at(1)); }},
      NUM("voxel_map.max_points", 60, voxel_map.max_points),
      NUM("voxel_map.min_eigen_value", 0.003, voxel_map.min_eigen_value),
      NUM("voxel_map.refit_every", 6, voxel_map.refit_every),
      NUM("voxel_map.sigma_num", 2.5, voxel_map.sigma_num),
      NUM("voxel_map.sliding_enabled", false, voxel_map.sliding_enabled),
      NUM("voxel_map.half_map_size_m", 50.0, voxel_map.half_map_size_m),
      NUM("voxel_map.sliding_threshold_m", 4.0, voxel_map.sliding_threshold_m),
      NUM("voxel_map.max_voxels", 100000, voxel_map.max_voxels),
      NUM("voxel_map.free_space.enabled", false, voxel_map.free_space.enabled),
      NUM("voxel_map.free_space.rays_per_scan", 500, voxel_map.free_space.rays_per_scan),
      NUM("voxel_map.free_space.margin_m", 0.2, voxel_map.free_space.margin_m),
      NUM("voxel_map.free_space.clear_after_scans", 5, voxel_map.free_space.clear_after_scans),
      NUM("voxel_map.free_space.max_range_m", 30.0, voxel_map.free_space.max_range_m),
      NUM("lio.max_iterations", 4, lio.max_iterations),
      NUM("lio.converge_rot_deg", 0.02, lio.converge_rot_deg),
      NUM("lio.converge_pos_m", 0.002, lio.converge_pos_m),
      NUM("lio.downsample_m", 0.2, lio.downsample_m),
      NUM("lio.weight_eps", 0.002, lio.weight_eps),
      NUM("lio.robust_sigma", 1.5, lio.robust_sigma),
      NUM("lio.wide_gate_prior_std_m", 0.2, lio.wide_gate_prior_std_m),
      NUM("lio.wide_gate_step_m", 0.06, lio.wide_gate_step_m),
      NUM("lio.wide_gate_step_deg", 0.6, lio.wide_gate_step_deg),
      NUM("lio.min_matched_ratio", 0.2, lio.min_matched_ratio),
      NUM("lio.max_rms_sigma", 12.0, lio.max_rms_sigma),
      NUM("lio.max_correction_m", 0.6, lio.max_correction_m),
      NUM("lio.max_correction_deg", 6.0, lio.max_correction_deg),
      NUM("lio.max_correction_sigma", 6.0, lio.max_correction_sigma),
      NUM("lio.noise.range_std_m", 0.03, lio.noise.range_std_m),
      NUM("lio.noise.bearing_std_deg", 0.06, lio.noise.bearing_std_deg),
      NUM("lio.estimate_extrinsic_rotation", true, lio.estimate_extrinsic_rotation),
      NUM("lio.estimate_extrinsic_translation", true, lio.estimate_extrinsic_translation),
      NUM("lio.extrinsic_prior_rotation_deg", 1.0, lio.extrinsic_prior_rotation_deg),
      NUM("lio.extrinsic_prior_translation_m", 0.05, lio.extrinsic_prior_translation_m),
      NUM("visual.pyramid_levels", 3, visual.pyramid_levels),
      NUM("visual.max_iterations", 6, visual.max_iterations),
      NUM("visual.img_point_cov", 1000.0, visual.img_point_cov),
      NUM("visual.outlier_threshold", 900.0, visual.outlier_threshold),
      NUM("visual.huber_threshold", 25.0, visual.huber_threshold),
      NUM("visual.huber_scale", 2.5, visual.huber_scale),
      NUM("visual.converge_rot_rad", 2e-5, visual.converge_rot_rad),
      NUM("visual.converge_pos_m", 2e-5, visual.converge_pos_m),
      NUM("visual.converge_expo", 2e-5, visual.converge_expo),
      NUM("visual.min_points", 12, visual.min_points),
      NUM("visual.max_correction_m", 0.4, visual.max_correction_m),
      NUM("visual.max_correction_deg", 6.0, visual.max_correction_deg),
      NUM("visual.max_correction_nis", 3.0, visual.max_correction_nis),
      NUM("visual.min_depth_m", 0.2, visual.min_depth_m),
      NUM("visual.occlusion_margin_m", 0.6, visual.occlusion_margin_m),
      NUM("visual.grid_cell_px", 32, visual.grid_cell_px),
      NUM("visual.max_map_points", 1500, visual.max_map_points),
      NUM("visual.max_new_points_per_frame", 200, visual.max_new_points_per_frame),
      NUM("visual.min_shi_tomasi", 9.0, visual.min_shi_tomasi),
      NUM("visual.max_consecutive_outliers", 4, visual.max_consecutive_outliers),
      NUM("visual.depth_edge_ratio", 0.4, visual.depth_edge_ratio),
      NUM("visual.refresh_depth_ratio", 1.3, visual.refresh_depth_ratio),
      NUM("visual.refresh_angle_deg", 9.0, visual.refresh_angle_deg),
      NUM("visual.estimate_exposure", false, visual.estimate_exposure),
      NUM("visual.calibration.estimate_rotation", false, visual.calibration.estimate_rotation),
      NUM("visual.calibration.estimate_translation", true, visual.calibration.estimate_translation),
      NUM("visual.calibration.estimate_time_offset", false,
          visual.calibration.estimate_time_offset),
      NUM("visual.calibration.prior_rotation_deg", 2.0, visual.calibration.prior_rotation_deg),
      NUM("visual.calibration.prior_translation_m", 0.1, visual.calibration.prior_translation_m),
      NUM("visual.calibration.prior_time_offset_ms", 20.0, visual.calibration.prior_time_offset_ms),
      NUM("visual.calibration.trace_period_s", 2.0, visual.calibration.trace_period_s),
      NUM("visual.calibration.settle_s", 2.0, visual.calibration.settle_s),
      NUM("visual.calibration.hold_after_reset", false, visual.calibration.hold_after_reset),
  };
  return k;
}

FrontendConfig parse(const std::string& yaml) {
  return parse_frontend_config(core::ConfigNode::from_string(yaml, "<test>").child("frontend"));
}

TEST(FrontendConfigKeys, EachKeyReachesTheEstimator) {
  const std::string shipped = read_file(kFrontendYaml);
  const FrontendConfig base = parse(shipped);
  const sensors::SensorConfig rig = sensors::load_sensor_config(kAviaRig);  // has a camera
  for (const KeyCase& k : frontend_keys()) {
    SCOPED_TRACE(k.key + ": " + k.value);
    EXPECT_NE(k.field(base), k.want) << "the test value must differ from the shipped one";
    const FrontendConfig c = parse(with_key(shipped, "frontend." + k.key, k.value));
    EXPECT_DOUBLE_EQ(k.field(c), k.want);
    const Estimator est(c, rig);
    EXPECT_DOUBLE_EQ(k.consumer ? k.consumer(est) : k.field(est.config()), k.want);
  }
}

// frontend.yaml as PyYAML's safe_dump writes it reads to the same value of every key.
TEST(FrontendConfigKeys, TheShippedFileRewrittenByPyYamlGivesTheSameValues) {
  const std::string rewritten = pyyaml_rewrite(kFrontendYaml);
  if (rewritten.empty()) GTEST_SKIP() << "/usr/bin/python3 cannot import yaml (python3-yaml)";
  const FrontendConfig ours = parse(read_file(kFrontendYaml)), theirs = parse(rewritten);
  for (const KeyCase& k : frontend_keys())
    EXPECT_DOUBLE_EQ(k.field(theirs), k.field(ours)) << k.key;
}

TEST(FrontendConfigKeys, EveryShippedKeyIsInTheTable) {
  std::set<std::string> table;
  for (const KeyCase& k : frontend_keys())
    table.insert(k.key);
  for (const std::string& key : leaf_keys(kFrontendYaml, "frontend"))
    EXPECT_TRUE(table.count(key)) << "frontend." << key << " has no case";
}

}  // namespace
}  // namespace rmgs::frontend
