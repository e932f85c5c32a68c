// Every key of the pipeline's sections (config/mapping.yaml: mapping with actor and ffm,
// render, tracking; the loop section) and of config/server.yaml changes its typed field in the
// PipelineConfig / ServerConfig that the tools and the server build their runs from; every
// key of the shipped files is in a table. A session's front-end mode follows server.yaml.
#include <gtest/gtest.h>

#include <functional>
#include <set>

#include "../config_key_table.hpp"
#include "core/config_node.hpp"
#include "service/pipeline_config.hpp"
#include "service/server_config.hpp"
#include "service/session_mode.hpp"

namespace rmgs::service {
namespace {

using rmgs_config_test::leaf_keys;
using rmgs_config_test::pyyaml_rewrite;
using rmgs_config_test::read_file;
using rmgs_config_test::with_key;

const std::string kMappingYaml = std::string(RMGS_SOURCE_DIR) + "/config/mapping.yaml";
const std::string kServerYaml = std::string(RMGS_SOURCE_DIR) + "/config/server.yaml";

template <class Config>
struct KeyCase {
  std::string key;    // dotted, from the file's root
  std::string value;  // YAML text, not the shipped value
  double want;
  std::function<double(const Config&)> field;
};
using PipelineKey = KeyCase<PipelineConfig>;
using ServerKey = KeyCase<ServerConfig>;

#define PIPE(key, v, member)                                                     \
  PipelineKey {                                                                  \
    key, #v, double(v), [](const PipelineConfig& c) { return double(c.member); } \
  }
#define SERVER(key, v, member)                                                 \
  ServerKey {                                                                  \
    key, #v, double(v), [](const ServerConfig& c) { return double(c.member); } \
  }

std::vector<PipelineKey> mapping_keys() {
  return {
      PIPE("tracking.mapping_nice", 5, tracking.mapping_nice),
      PIPE("tracking.mapper_nice", 3, tracking.mapper_nice),
      PIPE("tracking.mapping_threads", 2, tracking.mapping_threads),
      PIPE("tracking.shed", false, tracking.shed),
      PIPE("tracking.shed_above_ms", 60.0, tracking.shed_above_ms),
      PIPE("tracking.calm_below_ms", 15.0, tracking.calm_below_ms),
      PIPE("tracking.calm_frames", 7, tracking.calm_frames),
      PIPE("tracking.max_level", 2, tracking.max_level),
      PIPE("mapping.train_scale", 0.25, mapper.train_scale),
      PIPE("mapping.drop_uncolored", false, mapper.drop_uncolored),
      {"mapping.init_variant", "no_pca", 1.0,
       [](const PipelineConfig& c) {
         return double(c.mapper.variant == mapping::InitVariant::kNoPca);
       }},
      PIPE("mapping.keyframes.keyframe_gap", 3, mapper.keyframes.keyframe_gap),
      PIPE("mapping.keyframes.loopframe_translation_m", 1.5,
           mapper.keyframes.loopframe_translation_m),
      PIPE("mapping.keyframes.loopframe_rotation_deg", 20.0,
           mapper.keyframes.loopframe_rotation_deg),
      PIPE("mapping.voxel_pca.voxel_size_m", 0.4, mapper.pca.voxel_size_m),
      PIPE("mapping.voxel_pca.max_depth", 3, mapper.pca.max_depth),
      PIPE("mapping.voxel_pca.min_points", 6, mapper.pca.min_points),
      PIPE("mapping.voxel_pca.tau_p_m2", 0.003, mapper.pca.tau_p_m2),
      PIPE("mapping.voxel_pca.tau_l", 12.0, mapper.pca.tau_l),
      PIPE("mapping.voxel_pca.reliability_max_trace", 0.02, mapper.pca.reliability_max_trace),
      PIPE("mapping.voxel_pca.eigen_floor_m2", 2e-6, mapper.pca.eigen_floor_m2),
      PIPE("mapping.init.initial_opacity", 0.6, mapper.init.initial_opacity),
      PIPE("mapping.init.beta_min", 0.4, mapper.init.beta_min),
      PIPE("mapping.init.beta_max", 1.2, mapper.init.beta_max),
      PIPE("mapping.init.sh_degree", 1, mapper.init.sh_degree),
      PIPE("mapping.init.min_scale_m", 0.002, mapper.init.min_scale_m),
      PIPE("mapping.init.max_scale_m", 1.5, mapper.init.max_scale_m),
      PIPE("mapping.init.model_sh_dc", true, mapper.init.model_sh_dc),
      PIPE("mapping.insertion.radius_m", 0.05, mapper.insertion.radius_m),
      PIPE("mapping.insertion.far_distance_m", 25.0, mapper.insertion.far_distance_m),
      PIPE("mapping.insertion.far_radius_m", 0.3, mapper.insertion.far_radius_m),
      PIPE("mapping.sky.enabled", false, mapper.sky.enabled),
      PIPE("mapping.sky.radius_m", 400.0, mapper.sky.radius_m),
      PIPE("mapping.sky.stride_px", 5, mapper.sky.stride_px),
      PIPE("mapping.sky.clear_radius_px", 7, mapper.sky.clear_radius_px),
      PIPE("mapping.sky.opacity", 0.8, mapper.sky.opacity),
      PIPE("mapping.sky.size_factor", 0.5, mapper.sky.size_factor),
      PIPE("mapping.actor.trainable_segments", 3, actor.trainable_segments),
      PIPE("mapping.actor.prune_every", 50, actor.prune_every),
      PIPE("mapping.actor.prune_opacity", 0.01, actor.prune_opacity),
      PIPE("mapping.actor.max_prune_ratio", 0.2, actor.max_prune_ratio),
      PIPE("mapping.actor.seed", 7, actor.seed),
      PIPE("mapping.actor.views.recent_segments", 3, actor.views.recent_segments),
      PIPE("mapping.actor.views.recent_views", 3, actor.views.recent_views),
      PIPE("mapping.actor.views.history_views", 2, actor.views.history_views),
      {"mapping.ffm.model", "m.onnx", 1.0,
       [](const PipelineConfig& c) { return double(c.ffm.model_path == "m.onnx"); }},
      {"render.backend", "cpu", 1.0,
       [](const PipelineConfig& c) { return double(c.render.kind == "cpu"); }},
      PIPE("render.deterministic", true, render.deterministic),
      PIPE("render.loss.lambda_rgb", 0.7, render.training.weights.rgb),
      PIPE("render.loss.lambda_ssim", 0.3, render.training.weights.ssim),
      PIPE("render.loss.lambda_depth", 0.2, render.training.weights.depth),
      PIPE("render.loss.support_alpha", 0.4, render.training.support_alpha),
      PIPE("render.loss.erode_radius_px", 3, render.training.erode_radius_px),
      PIPE("render.adam.lr_means", 0.5, render.training.adam.lr_means),
      PIPE("render.adam.lr_log_scales", 0.25, render.training.adam.lr_log_scales),
      PIPE("render.adam.lr_rotations", 0.125, render.training.adam.lr_rotations),
      PIPE("render.adam.lr_opacity", 0.0625, render.training.adam.lr_opacity),
      PIPE("render.adam.lr_sh_dc", 0.5, render.training.adam.lr_sh_dc),
      PIPE("render.adam.lr_sh_rest", 0.25, render.training.adam.lr_sh_rest),
      PIPE("render.adam.beta1", 0.75, render.training.adam.beta1),
      PIPE("render.adam.beta2", 0.5, render.training.adam.beta2),
      PIPE("render.adam.eps", 0.25, render.training.adam.eps),
      {"render.background", "[0.5, 0.25, 1]", 0.25,
       [](const PipelineConfig& c) { return c.render.training.background[1]; }},
  };
}

// Values chosen to be nobody's default (the loop closer's defaults are measured, issue 18).
std::vector<PipelineKey> loop_keys() {
  return {
      PIPE("loop.enabled", false, loop.enabled),
      PIPE("loop.in_session_loops", false, loop.in_session_loops),
      PIPE("loop.candidate_radius_m", 7.25, loop.candidate_radius_m),
      PIPE("loop.skip_recent", 77, loop.skip_recent),
      PIPE("loop.min_time_gap_s", 17.25, loop.min_time_gap_s),
      PIPE("loop.max_attempts", 7, loop.max_attempts),
      PIPE("loop.loopframes_between_loops", 77, loop.loopframes_between_loops),
      PIPE("loop.stored_candidate_radius_m", 7.25, loop.stored_candidate_radius_m),
      PIPE("loop.target_segments_around", 77, loop.target_segments_around),
      PIPE("loop.target_max_distance_m", 7.25, loop.target_max_distance_m),
      PIPE("loop.voxel_m", 0.0725, loop.voxel_m),
      PIPE("loop.coarse_max_correspondence_m", 7.25, loop.coarse_max_correspondence_m),
      PIPE("loop.fine_max_correspondence_m", 7.25, loop.gicp.max_correspondence_m),
      PIPE("loop.max_iterations", 777, loop.gicp.max_iterations),
      PIPE("loop.min_inlier_ratio", 0.0725, loop.acceptance.min_inlier_ratio),
      PIPE("loop.max_rmse_m", 0.725, loop.acceptance.max_rmse_m),
      PIPE("loop.max_correction_m", 77.25, loop.max_correction_m),
      PIPE("loop.max_correction_drift_ratio", 0.725, loop.max_correction_drift_ratio),
      PIPE("loop.max_correction_deg", 77.25, loop.max_correction_deg),
      PIPE("loop.min_loop_correction_m", 0.0725, loop.min_loop_correction_m),
      PIPE("loop.min_loop_correction_deg", 0.725, loop.min_loop_correction_deg),
      PIPE("loop.loop_information_scale", 7.25, loop.loop_information_scale),
      PIPE("loop.odometry_min_sigma_m", 0.0725, loop.odometry_min_sigma_m),
      PIPE("loop.odometry_min_sigma_deg", 0.725, loop.odometry_min_sigma_deg),
      PIPE("loop.loop_loss_scale", 7.25, loop.graph.loop_loss_scale),
      PIPE("loop.graph_max_iterations", 777, loop.solve.max_iterations),
  };
}

std::vector<ServerKey> server_keys() {
  const auto text = [](std::string ServerConfig::*m, const char* want) {
    return [m, want](const ServerConfig& c) { return double(c.*m == want); };
  };
  return {
      {"server.host", "0.0.0.0", 1.0, text(&ServerConfig::host, "0.0.0.0")},
      SERVER("server.grpc_port", 50052, grpc_port),
      SERVER("server.http_port", 8081, http_port),
      {"server.data_dir", "elsewhere", 1.0, text(&ServerConfig::data_dir, "elsewhere")},
      SERVER("server.max_sessions", 2, max_sessions),
      SERVER("server.max_message_mib", 32, max_message_mib),
      {"server.token_file", "token", 1.0, text(&ServerConfig::token_file, "token")},
      {"server.tls", "{cert: c.pem, key: k.pem}", 1.0,
       [](const ServerConfig& c) { return double(c.tls_cert == "c.pem" && c.tls_key == "k.pem"); }},
      SERVER("server.finish_refine_s", 30.0, finish_refine_s),
      SERVER("server.max_refine_s", 600.0, max_refine_s),
      SERVER("server.ingest_capacity", 256, pipeline.ingest_capacity),
      SERVER("server.ingest_capacity_mib", 64, pipeline.ingest_capacity_mib),
      SERVER("server.checkpoint_every_segments", 3, checkpoint_every_segments),
      SERVER("server.idle_finish_s", 300.0, idle_finish_s),
      SERVER("viewer.tile_size_m", 4.0, viewer.tile_size_m),
      SERVER("viewer.publish_period_s", 1.0, viewer.publish_period_s),
      SERVER("viewer.send_buffer_bytes", 1048576, viewer.send_buffer_bytes),
      SERVER("viewer.sh1", false, viewer.sh1),
      {"viewer.web_root", "web", 1.0,
       [](const ServerConfig& c) { return double(c.viewer.web_root == "web"); }},
      // The pipeline's sections in server.yaml take the same route as in mapping.yaml.
      SERVER("frontend.lio.max_iterations", 3, pipeline.frontend.lio.max_iterations),
      SERVER("mapping.keyframes.keyframe_gap", 4, pipeline.mapper.keyframes.keyframe_gap),
      SERVER("mapping.actor.prune_every", 60, pipeline.actor.prune_every),
      SERVER("render.loss.lambda_depth", 0.3, pipeline.render.training.weights.depth),
      SERVER("loop.max_attempts", 9, pipeline.loop.max_attempts),
      SERVER("tracking.max_level", 5, pipeline.tracking.max_level),
  };
}

PipelineConfig parse_pipeline(const std::string& yaml) {
  const core::ConfigNode root = core::ConfigNode::from_string(yaml, "<test>");
  PipelineConfig c;
  read_pipeline_sections(root, c);
  root.check_no_unknown_keys();
  return c;
}

ServerConfig parse_server(const std::string& yaml) {
  return parse_server_config(core::ConfigNode::from_string(yaml, "<test>"));
}

template <class Config, class Parse>
void check_keys(const std::string& shipped, const std::vector<KeyCase<Config>>& keys, Parse parse) {
  const Config base = parse(shipped);
  for (const auto& k : keys) {
    SCOPED_TRACE(k.key + ": " + k.value);
    EXPECT_NE(k.field(base), k.want) << "the test value must differ from the shipped one";
    EXPECT_DOUBLE_EQ(k.field(parse(with_key(shipped, k.key, k.value))), k.want);
  }
}

template <class Config>
std::set<std::string> key_set(const std::vector<KeyCase<Config>>& keys) {
  std::set<std::string> s;
  for (const auto& k : keys)
    s.insert(k.key);
  return s;
}

TEST(ConfigKeys, EachMappingKeyReachesThePipelineConfig) {
  check_keys(read_file(kMappingYaml), mapping_keys(), parse_pipeline);
  check_keys(read_file(kMappingYaml), loop_keys(), parse_pipeline);
}

TEST(ConfigKeys, EachServerKeyReachesTheServerConfig) {
  check_keys(read_file(kServerYaml), server_keys(), parse_server);
}

template <class Config, class Parse>
void check_same_after_pyyaml(const std::string& path, const std::vector<KeyCase<Config>>& keys,
                             Parse parse) {
  const std::string rewritten = pyyaml_rewrite(path);
  if (rewritten.empty()) GTEST_SKIP() << "/usr/bin/python3 cannot import yaml (python3-yaml)";
  const Config ours = parse(read_file(path)), theirs = parse(rewritten);
  for (const auto& k : keys)
    EXPECT_DOUBLE_EQ(k.field(theirs), k.field(ours)) << path << ": " << k.key;
}

TEST(ConfigKeys, ShippedFilesRewrittenByPyYamlGiveTheSameValues) {
  check_same_after_pyyaml(kMappingYaml, mapping_keys(), parse_pipeline);
  check_same_after_pyyaml(kMappingYaml, loop_keys(), parse_pipeline);
  check_same_after_pyyaml(kServerYaml, server_keys(), parse_server);
}

TEST(ConfigKeys, EveryShippedKeyIsInATable) {
  const auto mapping = key_set(mapping_keys());
  for (const std::string& key : leaf_keys(kMappingYaml))
    EXPECT_TRUE(mapping.count(key)) << "mapping.yaml: " << key << " has no case";
  const auto server = key_set(server_keys());
  for (const std::string& key : leaf_keys(kServerYaml)) {
    const std::string owner = key.substr(0, key.rfind('.'));  // server.tls.cert: server.tls
    EXPECT_TRUE(server.count(key) || server.count(owner))
        << "server.yaml: " << key << " has no case";
  }
}

// server.yaml's frontend.mode was parsed and then ignored: a session that did not ask for a
// mode ran livo whenever the rig had a camera.
TEST(ConfigKeys, ASessionsModeFollowsTheServersFrontendMode) {
  using frontend::FrontendMode;
  const FrontendMode lio = FrontendMode::kLio, livo = FrontendMode::kLivo;
  EXPECT_EQ(session_mode(v1::TRACKING_MODE_UNSPECIFIED, lio, true), lio);
  EXPECT_EQ(session_mode(v1::TRACKING_MODE_UNSPECIFIED, livo, true), livo);
  EXPECT_EQ(session_mode(v1::TRACKING_MODE_UNSPECIFIED, livo, false), lio);  // no camera
  EXPECT_EQ(session_mode(v1::TRACKING_MODE_LIVO, lio, true), livo);          // the request wins
  EXPECT_EQ(session_mode(v1::TRACKING_MODE_LIO, livo, true), lio);
  EXPECT_THROW(session_mode(v1::TRACKING_MODE_LIVO, livo, false), core::InputError);
  // The route from the file: a server configured for lio.
  const ServerConfig c = parse_server(with_key(read_file(kServerYaml), "frontend.mode", "lio"));
  EXPECT_EQ(session_mode(v1::TRACKING_MODE_UNSPECIFIED, c.pipeline.frontend.mode, true), lio);
}

}  // namespace
}  // namespace rmgs::service
