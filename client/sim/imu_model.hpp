// The simulated IMU: ideal readings from the trajectory plus white noise and random-walk
// biases, reported in g like a Livox IMU.
//
// Ideal readings: gyro = ω (IMU frame); specific force a_I = R_WIᵀ (a_W − g_W) with
// g_W = (0, 0, −9.80665) m/s², so an IMU at rest reads +1 g along its z axis.
// Errors of a real IMU (realism profile, imu_errors.hpp), when given: the ideal reading is
// first multiplied by the scale/misalignment matrix, then the turn-on bias and vibration are
// added; the noise comes on top. Zero errors leave every sample bit-identical.
// Noise (Kalibr convention, densities in sensors::ImuNoise): per sample, white noise
// σ = density · √rate; each bias takes a random-walk step σ = density / √rate per sample.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"
#include "sim/imu_errors.hpp"
#include "sim/noise.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

// Standard gravity in the world frame, m/s².
inline const Eigen::Vector3d kGravityWorld(0.0, 0.0, -sensors::kStandardGravity);

struct ImuParams {
  double rate_hz = 200;  // FAST-LIVO2 Avia rig: 200 Hz IMU
  sensors::ImuNoise noise;
  Eigen::Vector3d initial_gyro_bias = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d initial_accel_bias = Eigen::Vector3d::Zero();  // m/s²
  bool report_in_g = true;  // Livox IMUs report acceleration in g
};

// The noise-free specific force of a trajectory state, m/s², IMU frame.
Eigen::Vector3d specific_force(const TrajectoryState& s);

class ImuModel {
 public:
  // noise_free: no white noise and the biases stay at zero (not at their initial values).
  // errors: drawn once here from the seed's own stream (draw_imu_errors; throws
  // core::InputError for invalid errors); they apply whether or not noise_free.
  ImuModel(const ImuParams& params, std::uint64_t seed, bool noise_free,
           const ImuErrors& errors = ImuErrors{});

  // The reading at `stamp` for state `s`. Call in time order, once per sample period:
  // each call after the first advances the bias random walk by one step.
  sensors::ImuSample measure(const TrajectoryState& s, sensors::TimeNs stamp);

  const Eigen::Vector3d& gyro_bias() const { return bg_; }
  const Eigen::Vector3d& accel_bias() const { return ba_; }
  const RealizedImuErrors& errors() const { return errors_; }

 private:
  Eigen::Vector3d gaussian3();

  ImuParams params_;
  bool noise_free_;
  RealizedImuErrors errors_;
  Rng rng_;
  Eigen::Vector3d bg_, ba_;
  bool first_ = true;
};

}  // namespace rmgs::sim
