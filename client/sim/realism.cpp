#include "sim/realism.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace rmgs::sim {
namespace {

// Typical: a carefully calibrated Avia rig on a robot (the figures; the IMU's from
// BMI088-class datasheets). Harsh: about 3×, a hand-carried or badly calibrated rig.
CalibrationErrors calibration_errors(double k) {
  CalibrationErrors c;
  c.lidar_imu_rotation_deg = 0.2 * k;
  c.lidar_imu_translation_m = 0.01 * k;
  c.camera_imu_rotation_deg = 0.5 * k;
  c.camera_imu_translation_m = 0.02 * k;
  c.camera_time_offset_ms = 5 * k;
  c.lidar_time_offset_ms = 1 * k;
  return c;
}

ImuErrors imu_errors(double k) {
  ImuErrors e;
  e.accel_scale_error = 0.003 * k;
  e.gyro_scale_error = 0.003 * k;
  e.axis_misalignment_deg = 0.1 * k;
  e.turn_on_gyro_bias_dps = 0.1 * k;
  e.turn_on_accel_bias_mps2 = 0.02 * k;
  e.vibration_accel_rms_mps2 = 0.3 * k;
  e.vibration_gyro_rms_dps = 0.5 * k;
  e.vibration_frequency_hz = 30;  // a drive train's band
  e.vibration_bandwidth_hz = 10;
  return e;
}

LidarEffects lidar_effects(double k) {
  LidarEffects e;
  e.beam_divergence_deg = 0.28;  // the sensor's, not worse on a worse rig
  e.dark_range_bias_m = 0.02 * k;
  e.blooming_radius_deg = 0.3 * k;
  e.spurious_points_per_scan = 20 * k * k;  // harsh: rain
  e.spurious_max_range_m = 5;
  e.body_max_elevation_deg = -30;  // the lowest rows of the 77° field of view
  e.body_half_azimuth_deg = 10 * k;
  // Typical: a robot's top plate inside the front-end's 0.8 m blind range (sensors.yaml), so
  // it tests that the blind filter drops it; harsh: a mount or carrier out at 1.2 m, beyond
  // it, so the body reaches the front-end as points that move with the sensor.
  e.body_range_m = k > 1 ? 1.2 : 0.5;
  return e;
}

CameraEffects camera_effects(double k) {
  CameraEffects e;
  e.rolling_shutter_readout_ms = 30;  // the sensor's, not worse on a worse rig
  e.exposure_time_ms = 4 * k;
  e.auto_exposure_step_db = 0.5;
  e.vignetting_corner_falloff = 0.25 * (k > 1 ? 1.6 : 1);
  e.jpeg_quality = k > 1 ? 70 : 80;
  e.sky_gain = 1.5 * (k > 1 ? 2 : 1);
  return e;
}

// Typical: a campus on a weekday; harsh: a busy one (crowds, traffic, full kerbs).
MoverEffects mover_effects(double k) {
  MoverEffects e;
  e.pedestrians_per_100m = k > 1 ? 8 : 3;
  e.crossings_per_100m = k > 1 ? 3 : 1;
  e.pedestrian_speed_mps = 1.3;  // people's, not worse on a worse rig
  e.cars_per_100m = k > 1 ? 2.5 : 1;
  e.car_speed_mps = 8;  // a campus's 30 km/h
  e.parked_cars_per_100m = k > 1 ? 10 : 5;
  e.session = 1;
  return e;
}

// Typical: rolling hills (road grades up to ~7 %), a 12 cm kerb, a 3 cm speed hump every
// ~100 m; harsh: steeper hills (~14 %), a 15 cm kerb, a 6 cm hump every ~50 m (terrain.hpp).
TerrainEffects terrain_effects(double k) {
  TerrainEffects e;
  e.hill_amplitude_m = k > 1 ? 1.6 : 0.8;
  e.hill_wavelength_m = 160;  // harsher hills are higher, not shorter
  e.kerb_height_m = k > 1 ? 0.15 : 0.12;
  e.bump_height_m = k > 1 ? 0.06 : 0.03;  // a gentle speed hump; a steep one
  e.bumps_per_km = k > 1 ? 20 : 10;
  return e;
}

RealismProfile scaled_profile(const std::string& name, double k) {
  RealismProfile p;
  p.name = name;
  p.calibration = calibration_errors(k);
  p.imu = imu_errors(k);
  p.lidar = lidar_effects(k);
  p.camera = camera_effects(k);
  p.movers = mover_effects(k);
  p.terrain = terrain_effects(k);
  return p;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names)
    s += (s.empty() ? "" : ", ") + n;
  return s;
}

RealismKey key(std::string name, std::string unit, std::string effect, std::string what,
               std::function<double&(RealismProfile&)> field) {
  return {std::move(name), std::move(unit), std::move(effect), std::move(what), std::move(field)};
}

std::vector<RealismKey> make_keys() {
  using P = RealismProfile;
  return {
      key("calibration.lidar_imu_rotation_deg", "deg", "lidar_imu_extrinsic",
          "true LiDAR-IMU rotation off the nominal",
          [](P& p) -> double& { return p.calibration.lidar_imu_rotation_deg; }),
      key("calibration.lidar_imu_translation_m", "m", "lidar_imu_extrinsic",
          "true LiDAR-IMU translation off the nominal",
          [](P& p) -> double& { return p.calibration.lidar_imu_translation_m; }),
      key("calibration.camera_imu_rotation_deg", "deg", "camera_imu_extrinsic",
          "true camera-IMU rotation off the nominal",
          [](P& p) -> double& { return p.calibration.camera_imu_rotation_deg; }),
      key("calibration.camera_imu_translation_m", "m", "camera_imu_extrinsic",
          "true camera-IMU translation off the nominal",
          [](P& p) -> double& { return p.calibration.camera_imu_translation_m; }),
      key("calibration.camera_time_offset_ms", "ms", "camera_time_offset",
          "camera stamps minus true capture times",
          [](P& p) -> double& { return p.calibration.camera_time_offset_ms; }),
      key("calibration.lidar_time_offset_ms", "ms", "lidar_time_offset",
          "LiDAR stamps minus true firing times",
          [](P& p) -> double& { return p.calibration.lidar_time_offset_ms; }),
      key("imu.accel_scale_error", "fraction", "imu_scale", "per-axis accelerometer scale error",
          [](P& p) -> double& { return p.imu.accel_scale_error; }),
      key("imu.gyro_scale_error", "fraction", "imu_scale", "per-axis gyro scale error",
          [](P& p) -> double& { return p.imu.gyro_scale_error; }),
      key("imu.axis_misalignment_deg", "deg", "imu_misalignment", "sensing axes off orthogonal",
          [](P& p) -> double& { return p.imu.axis_misalignment_deg; }),
      key("imu.turn_on_gyro_bias_dps", "deg/s", "imu_turn_on_bias", "gyro bias at power-on",
          [](P& p) -> double& { return p.imu.turn_on_gyro_bias_dps; }),
      key("imu.turn_on_accel_bias_mps2", "m/s^2", "imu_turn_on_bias",
          "accelerometer bias at power-on",
          [](P& p) -> double& { return p.imu.turn_on_accel_bias_mps2; }),
      key("imu.vibration_accel_rms_mps2", "m/s^2", "imu_vibration",
          "vibration in the specific force",
          [](P& p) -> double& { return p.imu.vibration_accel_rms_mps2; }),
      key("imu.vibration_gyro_rms_dps", "deg/s", "imu_vibration", "vibration in the rates",
          [](P& p) -> double& { return p.imu.vibration_gyro_rms_dps; }),
      key("imu.vibration_frequency_hz", "Hz", "imu_vibration", "vibration band centre",
          [](P& p) -> double& { return p.imu.vibration_frequency_hz; }),
      key("imu.vibration_bandwidth_hz", "Hz", "imu_vibration", "vibration band width",
          [](P& p) -> double& { return p.imu.vibration_bandwidth_hz; }),
      key("lidar.beam_divergence_deg", "deg", "lidar_mixed_edges",
          "beam divergence: mixed points at depth edges",
          [](P& p) -> double& { return p.lidar.beam_divergence_deg; }),
      key("lidar.dark_range_bias_m", "m", "lidar_intensity_bias",
          "range bias of a reflectivity-0 return (0 at 100)",
          [](P& p) -> double& { return p.lidar.dark_range_bias_m; }),
      key("lidar.blooming_radius_deg", "deg", "lidar_blooming", "halo around retro-reflectors",
          [](P& p) -> double& { return p.lidar.blooming_radius_deg; }),
      key("lidar.spurious_points_per_scan", "points", "lidar_spurious", "dust and rain returns",
          [](P& p) -> double& { return p.lidar.spurious_points_per_scan; }),
      key("lidar.spurious_max_range_m", "m", "lidar_spurious", "farthest spurious return",
          [](P& p) -> double& { return p.lidar.spurious_max_range_m; }),
      key("lidar.body_max_elevation_deg", "deg", "lidar_body", "the carrier's body: top edge",
          [](P& p) -> double& { return p.lidar.body_max_elevation_deg; }),
      key("lidar.body_half_azimuth_deg", "deg", "lidar_body", "the carrier's body: half width",
          [](P& p) -> double& { return p.lidar.body_half_azimuth_deg; }),
      key("lidar.body_range_m", "m", "lidar_body", "the carrier's body: range",
          [](P& p) -> double& { return p.lidar.body_range_m; }),
      key("camera.rolling_shutter_readout_ms", "ms", "camera_rolling_shutter",
          "first to last row exposure",
          [](P& p) -> double& { return p.camera.rolling_shutter_readout_ms; }),
      key("camera.exposure_time_ms", "ms", "camera_motion_blur", "exposure time (motion blur)",
          [](P& p) -> double& { return p.camera.exposure_time_ms; }),
      key("camera.auto_exposure_step_db", "dB", "camera_auto_exposure", "auto-exposure gain step",
          [](P& p) -> double& { return p.camera.auto_exposure_step_db; }),
      key("camera.vignetting_corner_falloff", "fraction", "camera_vignetting",
          "brightness lost at the corners",
          [](P& p) -> double& { return p.camera.vignetting_corner_falloff; }),
      key("camera.jpeg_quality", "1-100", "camera_jpeg", "JPEG quality (0: the preset's)",
          [](P& p) -> double& { return p.camera.jpeg_quality; }),
      key("camera.sky_gain", "factor", "camera_sky", "sky radiance gain before clipping (0: 1)",
          [](P& p) -> double& { return p.camera.sky_gain; }),
      key("movers.pedestrians_per_100m", "1/100m", "pedestrians",
          "walkers along the kerbs, per 100 m of road",
          [](P& p) -> double& { return p.movers.pedestrians_per_100m; }),
      key("movers.crossings_per_100m", "1/100m/lap", "pedestrians",
          "pedestrians crossing the road ahead of the rig",
          [](P& p) -> double& { return p.movers.crossings_per_100m; }),
      key("movers.pedestrian_speed_mps", "m/s", "pedestrians", "mean walking speed (each ±20 %)",
          [](P& p) -> double& { return p.movers.pedestrian_speed_mps; }),
      key("movers.cars_per_100m", "1/100m", "traffic", "oncoming cars in the left lane",
          [](P& p) -> double& { return p.movers.cars_per_100m; }),
      key("movers.car_speed_mps", "m/s", "traffic", "speed of the oncoming cars",
          [](P& p) -> double& { return p.movers.car_speed_mps; }),
      key("movers.parked_cars_per_100m", "1/100m", "parked_cars",
          "cars parked at the right kerb, redrawn every lap",
          [](P& p) -> double& { return p.movers.parked_cars_per_100m; }),
      key("movers.session", "index", "parked_cars",
          "recording session: which cars are parked (a whole number)",
          [](P& p) -> double& { return p.movers.session; }),
      key("terrain.hill_amplitude_m", "m", "terrain_hills", "amplitude of each hill wave",
          [](P& p) -> double& { return p.terrain.hill_amplitude_m; }),
      key("terrain.hill_wavelength_m", "m", "terrain_hills", "wavelength of the first hill wave",
          [](P& p) -> double& { return p.terrain.hill_wavelength_m; }),
      key("terrain.kerb_height_m", "m", "terrain_kerbs", "road surface to pavement step",
          [](P& p) -> double& { return p.terrain.kerb_height_m; }),
      key("terrain.bump_height_m", "m", "terrain_bumps", "speed hump height",
          [](P& p) -> double& { return p.terrain.bump_height_m; }),
      key("terrain.bumps_per_km", "1/km", "terrain_bumps", "speed humps per km of road",
          [](P& p) -> double& { return p.terrain.bumps_per_km; }),
  };
}

// Options that may be negative: an elevation below the horizon, a sensor clock behind the
// IMU's.
bool may_be_negative(const std::string& name) {
  return name == "lidar.body_max_elevation_deg" || name == "calibration.camera_time_offset_ms" ||
         name == "calibration.lidar_time_offset_ms";
}

}  // namespace

std::vector<std::string> realism_profile_names() {
  return {"ideal", "typical", "harsh"};
}

RealismProfile realism_profile(const std::string& name) {
  if (name == "ideal") return RealismProfile{};
  if (name == "typical") return scaled_profile(name, 1);
  if (name == "harsh") return scaled_profile(name, 3);
  throw core::InputError("unknown realism profile '" + name +
                         "' (one of: " + joined(realism_profile_names()) + ")");
}

const std::vector<RealismKey>& realism_keys() {
  static const std::vector<RealismKey> keys = make_keys();
  return keys;
}

std::vector<std::string> realism_effects() {
  std::vector<std::string> effects;
  for (const RealismKey& k : realism_keys())
    if (effects.empty() || effects.back() != k.effect) effects.push_back(k.effect);
  return effects;
}

void set_realism_key(RealismProfile& profile, const std::string& name, double value) {
  for (const RealismKey& k : realism_keys()) {
    if (k.name != name) continue;
    if (!std::isfinite(value) || (value < 0 && !may_be_negative(name)))
      throw core::InputError("realism option " + name + " must be a finite number >= 0");
    k.field(profile) = value;
    profile.name = "custom";
    return;
  }
  std::vector<std::string> names;
  for (const RealismKey& k : realism_keys())
    names.push_back(k.name);
  throw core::InputError("unknown realism option '" + name + "' (one of: " + joined(names) + ")");
}

RealismProfile only_effects(const RealismProfile& profile,
                            const std::vector<std::string>& effects) {
  const std::vector<std::string> valid = realism_effects();
  for (const std::string& e : effects)
    if (std::find(valid.begin(), valid.end(), e) == valid.end())
      throw core::InputError("unknown realism effect '" + e + "' (one of: " + joined(valid) + ")");
  RealismProfile from = profile, out;
  out.name = profile.name + " only " + joined(effects);
  for (const RealismKey& k : realism_keys())
    if (std::find(effects.begin(), effects.end(), k.effect) != effects.end())
      k.field(out) = k.field(from);
  return out;
}

bool is_ideal(const RealismProfile& profile) {
  RealismProfile p = profile;
  for (const RealismKey& k : realism_keys())
    if (k.field(p) != 0) return false;
  return true;
}

nlohmann::json realism_json(const RealismProfile& profile) {
  RealismProfile p = profile;
  nlohmann::json j;
  j["name"] = profile.name;
  for (const RealismKey& k : realism_keys())
    j[k.name] = k.field(p);
  return j;
}

}  // namespace rmgs::sim
