#include "sim/manifest.hpp"

#include <cmath>
#include <fstream>

#include "core/error.hpp"
#include "sim/imu_errors.hpp"
#include "sim/manifest_json.hpp"
#include "sim/mover_records.hpp"
#include "sim/mover_traffic.hpp"
#include "sim/presets.hpp"
#include "sim/terrain.hpp"
#include "sim/true_calibration.hpp"

namespace rmgs::sim {
namespace {

using nlohmann::json;

// A float parameter as the decimal it was written as (0.35f, not 0.3499999940395355).
double dec(float x) {
  return std::round(static_cast<double>(x) * 1e6) / 1e6;
}

json road_trajectory_json(const TrajectoryParams& p, const Trajectory& traj) {
  json w = json::array();
  for (const auto& v : p.waypoints)
    w.push_back(json::array({v.x(), v.y()}));
  return {{"waypoints_m", w},
          {"harmonics", traj.curve().harmonics()},
          {"loops", p.loops},
          {"nominal_duration_s", p.nominal_duration},
          {"static_duration_s", p.static_duration},
          {"ramp_duration_s", p.ramp_duration},
          {"height_m", p.height},
          {"height_amplitude_m", p.height_amplitude},
          {"height_wavelength_m", p.height_wavelength},
          {"bounce_amplitude_m", p.bounce_amplitude},
          {"bounce_wavelength_m", p.bounce_wavelength},
          {"pitch_amplitude_deg", p.pitch_amplitude_deg},
          {"pitch_wavelength_m", p.pitch_wavelength},
          {"roll_amplitude_deg", p.roll_amplitude_deg},
          {"roll_wavelength_m", p.roll_wavelength},
          {"loop_length_m", traj.loop_length()},
          {"cruise_speed_mps", traj.cruise_speed()},
          {"T_scene_world", pose_json(traj.T_scene_world())}};
}

// The hand-held motion channels and the ground slope are written only when set, so the
// presets without them keep their manifests.
json trajectory_json(const TrajectoryParams& p, const Trajectory& traj) {
  json out = road_trajectory_json(p, traj);
  if (p.yaw_amplitude_deg != 0) {
    out["yaw_amplitude_deg"] = p.yaw_amplitude_deg;
    out["yaw_wavelength_m"] = p.yaw_wavelength;
    out["yaw_burst_wavelength_m"] = p.yaw_burst_wavelength;
  }
  if (!p.ground_slope.isZero())
    out["ground_slope"] = json::array({p.ground_slope.x(), p.ground_slope.y()});
  if (p.shake_amplitude_deg != 0) {
    out["shake_amplitude_deg"] = p.shake_amplitude_deg;
    out["shake_wavelength_m"] = p.shake_wavelength;
  }
  return out;
}

json imu_json(const ImuParams& p) {
  return {{"rate_hz", p.rate_hz},
          {"gyro_noise_density", p.noise.gyro_noise_density},
          {"accel_noise_density", p.noise.accel_noise_density},
          {"gyro_bias_random_walk", p.noise.gyro_bias_random_walk},
          {"accel_bias_random_walk", p.noise.accel_bias_random_walk},
          {"initial_gyro_bias", vector_json(p.initial_gyro_bias)},
          {"initial_accel_bias", vector_json(p.initial_accel_bias)},
          {"report_in_g", p.report_in_g},
          {"gravity_mps2", sensors::kStandardGravity}};
}

json lidar_json(const LidarParams& p) {
  return {{"fov_h_deg", p.pattern.fov_h_deg},
          {"fov_v_deg", p.pattern.fov_v_deg},
          {"point_rate_hz", p.pattern.point_rate_hz},
          {"lines", p.pattern.lines},
          {"prism1_hz", p.pattern.prism1_hz},
          {"prism2_hz", p.pattern.prism2_hz},
          {"scan_rate_hz", p.scan_rate_hz},
          {"range_noise_m", p.range_noise_m},
          {"bearing_noise_deg", p.bearing_noise_deg},
          {"range_10pct_m", p.range_10pct_m},
          {"range_80pct_m", p.range_80pct_m},
          {"min_range_m", p.min_range_m},
          {"base_dropout", p.base_dropout},
          {"grazing_cos", p.grazing_cos},
          {"no_return_points", "omitted"},
          {"blind_range_points", "returned (the front-end drops them)"}};
}

json camera_json(const CameraParams& p) {
  const auto& K = p.intrinsics;
  const auto& s = p.shading;
  return {{"width", K.width},
          {"height", K.height},
          {"fx", K.fx},
          {"fy", K.fy},
          {"cx", K.cx},
          {"cy", K.cy},
          {"distortion_k1k2p1p2k3", K.distortion},
          {"rate_hz", p.rate_hz},
          {"jpeg_quality", p.jpeg_quality},
          {"exposure_amplitude", p.exposure_amplitude},
          {"exposure_period_s", p.exposure_period_s},
          {"held_out_every", p.held_out_every},
          {"sun_direction", json::array({dec(s.sun_direction.x()), dec(s.sun_direction.y()),
                                         dec(s.sun_direction.z())})},
          {"ambient", dec(s.ambient)},
          {"sky_brightness", dec(s.sky_brightness)},
          {"sun_intensity", dec(s.sun_intensity)},
          {"shadows", s.shadows}};
}

json corridors_json(const std::vector<CorridorSpec>& corridors, const Trajectory& trajectory,
                    double duration_s) {
  json out = json::array();
  for (const CorridorSpec& c : corridors) {
    json passages = json::array();
    for (const auto& [enter, leave] : corridor_passages(c, trajectory, duration_s))
      passages.push_back(json::array({enter, leave}));
    out.push_back({{"start_xy_m", json::array({c.start.x(), c.start.y()})},
                   {"end_xy_m", json::array({c.end.x(), c.end.y()})},
                   {"length_m", (c.end - c.start).norm()},
                   {"width_m", c.width},
                   {"height_m", c.height},
                   {"wall_thickness_m", c.wall_thickness},
                   {"clear_view_m", c.clear_view_m},
                   {"imu_inside_s", passages}});
  }
  return out;
}

// Only written when an option differs from its default, so default runs keep the
// manifest they always had.
bool has_robustness_options(const GeneratorOptions& o) {
  return o.accel_unit || o.lidar_dropout > 0 || o.camera_blackout;
}

json robustness_json(const SimPreset& preset, const GeneratorOptions& o,
                     const GeneratorSummary& summary) {
  json blackout = nullptr;
  if (o.camera_blackout)
    blackout = {{"start_s", o.camera_blackout->start_s},
                {"duration_s", o.camera_blackout->duration_s}};
  return {{"accel_unit", preset.imu.report_in_g ? "g" : "mps2"},
          {"lidar_dropout", o.lidar_dropout},
          {"lidar_scans_dropped", summary.lidar_scans_dropped},
          {"camera_blackout", blackout},
          {"images_blacked_out", summary.images_blacked_out}};
}

}  // namespace

json make_manifest(const SimPreset& preset, const GeneratorOptions& options,
                   const Trajectory& trajectory, const GeneratorSummary& summary,
                   const std::vector<Mover>& movers) {
  const auto& L = preset.layout;
  json j;
  j["generator"] = kGeneratorVersion;
  j["preset"] = preset.name;
  j["description"] = preset.description;
  j["seed"] = summary.seed;
  j["noise"] = options.noise;
  j["camera"] = options.camera;
  j["start_stamp_ns"] = preset.start_stamp_ns;
  j["duration_s"] = summary.duration_s;
  j["path_length_m"] = summary.path_length_m;
  j["counts"] = {
      {"imu", summary.imu_messages},          {"lidar", summary.lidar_messages},
      {"images", summary.image_messages},     {"held_out_images", summary.held_out_images},
      {"lidar_points", summary.lidar_points}, {"lidar_shots", summary.lidar_shots}};
  j["files"] = {{"bag", preset.name + ".bag"},      {"bag_bytes", summary.bag_bytes},
                {"groundtruth", "groundtruth.tum"}, {"sensors", "sensors.yaml"},
                {"dataset", "dataset.yaml"},        {"held_out", "held_out.txt"}};
  const char* comp = options.compression == bag::BagCompression::kLz4   ? "lz4"
                     : options.compression == bag::BagCompression::kBz2 ? "bz2"
                                                                        : "none";
  j["bag_compression"] = comp;
  j["frames"] = {{"world", "gravity aligned, z up, origin at the first IMU pose"},
                 {"groundtruth", "T_world_imu"},
                 {"lidar", "Livox: x forward, y left, z up"},
                 {"camera", "OpenCV: x right, y down, z forward"}};
  j["trajectory"] = trajectory_json(preset.trajectory, trajectory);
  j["scene"] = {{"road_half_width_m", L.road_half_width},
                {"building_setback_m", L.building_setback},
                {"extent_margin_m", L.extent_margin},
                {"road_sample_spacing_m", preset.road_sample_spacing_m},
                {"road_centerline_points", L.road_centerline.size()},
                {"layout_seed", L.seed}};
  if (!L.corridors.empty())
    j["scene"]["corridors"] = corridors_json(L.corridors, trajectory, summary.duration_s);
  if (const FacadeStreetSpec& f = L.facade_street; f.bay_m > 0) {
    j["scene"]["facade_street"] = {
        {"bay_nominal_m", f.bay_m},
        {"bay_m", facade_bay_pitch(f, RoadCenterline(L.road_centerline).length())},
        {"building_size_m", {f.width_m, f.depth_m, f.height_m}},
        {"setback_m", f.setback_m},
        {"lamp_offset_m", f.lamp_offset_m}};
  }
  if (has_robustness_options(options)) j["robustness"] = robustness_json(preset, options, summary);
  // Only when some effect is on, so the ideal profile's manifest is the one it always was.
  if (!is_ideal(options.realism)) {
    j["realism"] = realism_json(options.realism);
    json& truth = j["realism"]["truth"];
    // The same draws as the generator's (pure functions of the options and the seed).
    truth["calibration"] = true_calibration_json(draw_true_calibration(
        options.realism.calibration, preset.T_imu_lidar, preset.T_imu_camera, preset.seed));
    truth["imu"] =
        imu_errors_json(draw_imu_errors(options.realism.imu, preset.seed, preset.imu.rate_hz));
    if (any_movers(options.realism.movers)) {
      truth["movers"] = movers_json(movers);
      truth["movers"]["lidar_points"] = summary.lidar_mover_points;
    }
    truth["terrain"] = terrain_truth_json(preset.trajectory.terrain.get(), trajectory);
  }
  j["imu"] = imu_json(preset.imu);
  j["lidar"] = lidar_json(preset.lidar);
  j["camera_model"] = camera_json(preset.camera);
  j["T_imu_lidar"] = pose_json(preset.T_imu_lidar);
  j["T_imu_camera"] = pose_json(preset.T_imu_camera);
  return j;
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw core::InputError("cannot write " + path);
  f << text;
  f.close();
  if (!f) throw core::InputError("writing " + path + " failed");
}

}  // namespace rmgs::sim
