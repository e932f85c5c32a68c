// Realism profiles for the simulator (issue 19, `rmgs-sim --realism PROFILE`): the errors a
// real rig has, each its own named option with its magnitude. The profile `ideal` (every
// option 0) leaves every generated file byte-identical to a generator without profiles;
// `typical` is a carefully calibrated Avia rig on a robot, `harsh` a hand-carried or badly
// calibrated one (about 3× typical). Every effect is seeded from the preset's seed through
// its own stream (noise.hpp derive_seed), so the same preset, seed and profile give the
// same bytes, and turning one effect on changes nothing that another draws.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/camera_effects.hpp"
#include "sim/imu_errors.hpp"
#include "sim/lidar_effects.hpp"
#include "sim/mover_traffic.hpp"
#include "sim/terrain.hpp"

namespace rmgs::sim {

// Calibration the user gets wrong: the data is made with the true extrinsics and time
// offsets, sensors.yaml carries the nominal ones (the preset's). The true extrinsic is the
// nominal one composed with a rotation of this angle about a seeded axis and a translation
// of this length along a seeded direction; the manifest records the true values.
struct CalibrationErrors {
  double lidar_imu_rotation_deg = 0;
  double lidar_imu_translation_m = 0;
  double camera_imu_rotation_deg = 0;
  double camera_imu_translation_m = 0;
  // A sensor's stamp is its true capture time plus this offset, ms (what sensors.yaml's
  // *_time_offset_ns would have to say, with the opposite sign, to undo it).
  double camera_time_offset_ms = 0;
  double lidar_time_offset_ms = 0;
};

struct RealismProfile {
  std::string name = "ideal";  // the profile it started from; "custom" once changed
  CalibrationErrors calibration;
  ImuErrors imu;
  LidarEffects lidar;
  CameraEffects camera;
  MoverEffects movers;     // a world that moves (mover_traffic.hpp)
  TerrainEffects terrain;  // hills and kerbs on the road presets
};

// One option of a profile: `group.key` (e.g. "camera.exposure_time_ms"), its unit, what it
// does, and the effect it belongs to (several keys can make one effect: an extrinsic's
// rotation and translation), for `--realism-only EFFECT`.
struct RealismKey {
  std::string name;
  std::string unit;
  std::string effect;
  std::string what;
  std::function<double&(RealismProfile&)> field;
};

// ideal, typical, harsh.
std::vector<std::string> realism_profile_names();
// Throws core::InputError naming the profiles when `name` is unknown.
RealismProfile realism_profile(const std::string& name);
// Every option, in documentation order.
const std::vector<RealismKey>& realism_keys();
// The effects, in documentation order (each a name of RealismKey::effect).
std::vector<std::string> realism_effects();
// Sets option `name` (a RealismKey name) to `value`. Throws core::InputError naming the
// valid keys for an unknown name, and for a value that is negative or not finite.
void set_realism_key(RealismProfile& profile, const std::string& name, double value);
// The ideal profile with only the options of `effects` taken from `profile`. Throws
// core::InputError naming the valid effects for an unknown one.
RealismProfile only_effects(const RealismProfile& profile, const std::vector<std::string>& effects);
// True when every option is 0: the generator's output is the ideal one.
bool is_ideal(const RealismProfile& profile);
// {"name": ..., "<group.key>": value, ...} for the manifest (every option).
nlohmann::json realism_json(const RealismProfile& profile);

}  // namespace rmgs::sim
