// Static IMU initialization (FAST-LIVO2's IMU_init): from a window of samples taken while
// the sensor stands still, the gravity direction and magnitude, the gyro bias and the unit of
// the accelerations. The initial state is gravity aligned with yaw 0 (W: z up, origin at the
// IMU position at initialization, DESIGN.md §4). Time int64 ns, units SI.
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "core/config_node.hpp"
#include "core/time.hpp"
#include "frontend/state.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

struct ImuInitConfig {
  // Static samples needed (FAST-LIVO2 averages 20 to 200 samples, MAX_INI_COUNT /
  // imu_int_frame; 100 is 0.5 s at 200 Hz).
  int window_samples = 100;
  // A sample whose |ω| exceeds this restarts the window (rad/s; chosen: well above MEMS gyro
  // bias and noise, below any deliberate motion).
  double max_gyro_norm = 0.1;
  // The window is static when the norm of the per-axis standard deviation of its block means
  // (below) is at most this (m/s²; chosen: 2× what a 1 m/s² push of 50 ms gives, well above
  // a MEMS accelerometer's noise).
  double max_accel_std = 0.2;
  // Blocks of this length, s, are averaged before the standard deviation is taken: a
  // machine's vibration (tens of Hz, zero mean; issue 19: 0.3 m/s² RMS per axis at 25-35 Hz
  // read 0.52 m/s² of raw std and no window was ever static) averages out, motion (a push, a
  // start) does not. Vibration below ~1 / (2 · block) Hz (a walking cadence) is not averaged
  // out: a carried rig is not standing still. 0: the raw samples' standard deviation.
  double static_block_s = 0.05;
  // The static mean's norm, in m/s² after the unit is applied, must be within this of
  // standard gravity (chosen; rejects a misread unit and a constant push).
  double max_gravity_deviation = 0.5;
  // After this long without a static window, initialize from the quietest window seen and
  // warn (chosen).
  double timeout_s = 5.0;
  // Initial covariance, variances per component (chosen: the pose is the world's origin,
  // yaw 0 by definition; roll/pitch and gyro bias from a static mean are good to ~1e-2).
  double init_cov_rot = 1e-4;         // rad²
  double init_cov_pos = 1e-6;         // m²
  double init_cov_vel = 1e-4;         // (m/s)²
  double init_cov_gyro_bias = 1e-4;   // (rad/s)²
  double init_cov_accel_bias = 1e-2;  // (m/s²)²: not observable from a static window
  double init_cov_gravity = 1e-4;     // (m/s²)²
  double init_cov_inv_exposure = 1e-4;
};

// Reads the keys above (all optional); throws ConfigError on an unknown key or a value out
// of range.
ImuInitConfig parse_imu_init_config(const core::ConfigNode& node);

struct ImuInitStatus {
  bool initialized = false;
  int static_samples = 0;   // in the current window
  int window_samples = 0;   // needed
  int restarts = 0;         // windows discarded because the sensor moved
  int invalid_samples = 0;  // non-finite or out-of-order samples skipped
  std::string last_restart_reason;
  // One line for the session status, e.g. "IMU init: 57/100 static samples (2 restarts:
  // rotating, |w| 0.35 rad/s > 0.1)".
  std::string message;
};

struct ImuInitResult {
  // x: stamp of the last sample used, R_world_imu gravity aligned (yaw 0), p = v = 0,
  // gyro_bias = mean gyro, accel_bias = 0, gravity = (0, 0, -|g|), inv_exposure = 1; P the
  // diagonal initial covariance of the config.
  Belief belief;
  sensors::AccelUnit unit = sensors::AccelUnit::kUnknown;  // kG or kMetersPerSecond2
  // The factor turning kUnknown-unit readings into m/s² (1 or kStandardGravity), for
  // ImuPropagator.
  double accel_scale = 1.0;
  double gravity_norm = 0;  // |mean accel| in m/s²
  double accel_std = 0;     // m/s², of the window used
  int samples_used = 0;
  bool forced = false;  // the timeout fired: the window used was not static by the limits
};

class ImuInitializer {
 public:
  // `configured_unit` (SensorConfig::accel_unit) applies to samples whose own unit is
  // kUnknown; when it is kUnknown too, the unit is detected from the static mean's norm (the
  // closer of 1 g and 9.80665 m/s²).
  explicit ImuInitializer(const ImuInitConfig& config = {},
                          sensors::AccelUnit configured_unit = sensors::AccelUnit::kUnknown);

  // Feeds one sample (in time order). Returns true once initialized (this call or before);
  // samples after that are ignored.
  bool add(const sensors::ImuSample& s);

  bool initialized() const { return status_.initialized; }
  const ImuInitStatus& status() const { return status_; }
  // Throws std::logic_error before initialization.
  const ImuInitResult& result() const;

 private:
  struct WindowStats {
    Eigen::Vector3d mean_accel;  // raw units
    Eigen::Vector3d mean_gyro;
    double scale = 1;  // raw accel unit to m/s²
    sensors::AccelUnit unit = sensors::AccelUnit::kUnknown;
    double accel_std = 0;      // m/s², of the samples
    double motion_std = 0;     // m/s², of the block means (ImuInitConfig::static_block_s)
    double max_gyro_norm = 0;  // rad/s
    double gravity_norm = 0;   // m/s²
  };
  WindowStats stats(const std::deque<sensors::ImuSample>& w) const;
  double quietness_score(const WindowStats& st) const;
  void restart(const std::string& reason);
  void finish(const std::deque<sensors::ImuSample>& w, const WindowStats& st, bool forced);
  void update_message();

  ImuInitConfig config_;
  sensors::AccelUnit configured_unit_;
  std::deque<sensors::ImuSample> window_;  // the current static window
  std::deque<sensors::ImuSample> recent_;  // the last window_samples samples, moving or not
  std::deque<sensors::ImuSample> best_;    // the quietest full window of recent_ so far
  double best_score_ = 0;
  bool have_first_ = false;
  core::TimeNs first_stamp_ = 0;
  core::TimeNs last_stamp_ = 0;
  ImuInitStatus status_;
  ImuInitResult result_;
};

}  // namespace rmgs::frontend
