// Online camera calibration (issue 19): the camera–IMU rotation, optionally its translation,
// and the camera's time offset, estimated by the visual update as part of the IESKF state
// (state.hpp: a correction of sensors.yaml's values, kCamRot…kCamTime). What is estimated and
// the priors are set here; the visual update adds the Jacobian columns of the estimated parts
// (photometric_update.cpp), and the estimator records the estimate and σ over time
// (CameraCalibrationTrace).
//
// Observability: the reference patches were sampled under the calibration of their time, so
// only the difference between two views is observed (photometric_update.hpp): the rotation
// through the parallax between reference and current view, the time offset through changes
// of motion (turns, accelerations), the translation only through the parallax of near
// points, weakly. Defaults, from bench/bench_realism.sh (docs/frontend.md): the rotation and
// the time offset are estimated, the translation is not; the calibration is held for
// settle_s after initialization (the start's transients otherwise read as a time offset of
// tens of ms). With the LiDAR–IMU extrinsic also wrong the rotation converges to the one that
// agrees with the LiDAR map (0.2° off on typical, the LiDAR's own error), which is what keeps
// the camera from pulling against the LiDAR (with visual.max_correction_nis).
#pragma once

#include <vector>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "core/time.hpp"
#include "frontend/state.hpp"

namespace rmgs::frontend {

struct CameraCalibrationConfig {
  bool estimate_rotation = true;
  bool estimate_translation = false;
  bool estimate_time_offset = true;
  // 1σ of sensors.yaml's values (the prior of the correction, zero mean). Chosen to cover
  // the harsh profile's errors (1.5°, 6 cm, 15 ms) at about 1σ–2σ.
  double prior_rotation_deg = 1.0;
  double prior_translation_m = 0.05;
  double prior_time_offset_ms = 10.0;
  // The trace keeps one sample per this much IMU time (s).
  double trace_period_s = 1.0;
  // The calibration is held at its prior for this long after the IMU initialized (s): while
  // the velocity, the biases and the first maps settle, their transients look like a time
  // offset and would be taken for one (drive_fast, docs/frontend.md).
  double settle_s = 5.0;
  // A reset of the front-end (a divergence detected) while the calibration is being
  // estimated puts it back to sensors.yaml's values and holds it there for the rest of the
  // session. Chosen on: with a LiDAR that constrains the attitude poorly the rotation
  // estimate ran away and the front-end diverged again and again (the degraded front-end on
  // the facades: 1.1° in 10 s, three resets; docs/frontend.md), while no typical or harsh
  // run resets at all.
  bool hold_after_reset = true;
  // The calibration is constant in the filter (no random walk: propagation leaves it as it
  // is), so its σ only shrinks; a mount that moves during a session is not followed.
};

// Throws std::invalid_argument naming the first field out of its range.
void validate(const CameraCalibrationConfig& config);

// Reads a `camera_calibration` section (keys as the fields above). Unknown keys and
// out-of-range values are core::ConfigError naming key and file.
CameraCalibrationConfig parse_camera_calibration_config(const core::ConfigNode& section);

// Sets the calibration block of `belief` to the configured prior: the correction to zero,
// its covariance diagonal (σ² of the estimated parts, kFixedCalibrationVariance for the others),
// uncorrelated with the rest of the state.
void set_calibration_prior(const CameraCalibrationConfig& config, Belief* belief);

// The calibration in effect, with 1σ from the state covariance.
struct CameraCalibrationSample {
  core::TimeNs t = 0;                             // IMU clock
  core::SE3 T_imu_camera;                         // the estimated extrinsic: nominal · correction
  core::Vec3 rotation_deg = core::Vec3::Zero();   // the correction's rotation vector, deg
  core::Vec3 translation_m = core::Vec3::Zero();  // the correction's translation, m (C)
  double time_offset_ms = 0;                      // total: sensors.yaml's offset + the correction
  core::Vec3 sigma_rotation_deg = core::Vec3::Zero();
  core::Vec3 sigma_translation_m = core::Vec3::Zero();
  double sigma_time_offset_ms = 0;
};

CameraCalibrationSample calibration_sample(const Belief& belief,
                                           const core::SE3& nominal_T_imu_camera,
                                           core::TimeNs nominal_time_offset_ns);

// The calibration over time: a sample at most every trace_period_s, and the latest.
class CameraCalibrationTrace {
 public:
  explicit CameraCalibrationTrace(double period_s = 1.0) : period_s_(period_s) {}
  void add(const CameraCalibrationSample& s);
  const std::vector<CameraCalibrationSample>& samples() const { return samples_; }
  bool empty() const { return samples_.empty(); }
  // The latest sample added (also kept when it was not due for the trace).
  const CameraCalibrationSample& latest() const { return latest_; }
  // The calibration was put back to sensors.yaml's values and held from IMU time `t` on
  // (hold_after_reset); 0 while it was not.
  void mark_held(core::TimeNs t) { held_at_ = t; }
  core::TimeNs held_at() const { return held_at_; }

 private:
  double period_s_;
  core::TimeNs held_at_ = 0;
  std::vector<CameraCalibrationSample> samples_;
  CameraCalibrationSample latest_;
};

// Writes the trace as CSV with a header: t_s, the estimated T_imu_camera (tx ty tz qx qy qz
// qw), the correction (rotation deg xyz, translation m xyz), the time offset ms and the σs.
// Throws core::InputError when the file cannot be written.
void write_calibration_csv(const std::string& path, const CameraCalibrationTrace& trace);

}  // namespace rmgs::frontend
