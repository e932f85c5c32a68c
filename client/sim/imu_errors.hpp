// What a real MEMS IMU adds to white noise and bias random walk (issue 19). All zero (the
// default) is the ideal IMU model: the samples are exactly those without this struct.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace rmgs::sim {

struct ImuErrors {
  // Per-axis scale factor errors: each axis's factor is 1 + s, s drawn (seeded) with
  // |s| ≈ this fraction (0.003 = 0.3 %), accelerometer and gyro separately.
  double accel_scale_error = 0;
  double gyro_scale_error = 0;
  // Axis misalignment: the sensing axes are off orthogonal by about this angle, deg (a
  // seeded small-angle matrix per sensor).
  double axis_misalignment_deg = 0;
  // Bias turn-on offsets: a constant added at power-on, drawn with about these magnitudes
  // (deg/s, m/s²), on top of the preset's initial biases and the random walk.
  double turn_on_gyro_bias_dps = 0;
  double turn_on_accel_bias_mps2 = 0;
  // Vibration added to the specific force and the rates: band-limited (centre frequency
  // and width, Hz: a walking cadence ~2 Hz, an engine band ~30 Hz), RMS amplitudes.
  double vibration_accel_rms_mps2 = 0;
  double vibration_gyro_rms_dps = 0;
  double vibration_frequency_hz = 0;
  double vibration_bandwidth_hz = 0;
};

// One sinusoid of a vibration: amplitude · sin(2π f t + phase), t in trajectory seconds.
struct VibrationTone {
  double amplitude = 0;  // rad/s (gyro) or m/s² (accel)
  double frequency_hz = 0;
  double phase_rad = 0;
};
using AxisVibration = std::array<std::vector<VibrationTone>, 3>;  // per IMU axis x, y, z

// The errors of one simulated IMU, drawn once per dataset from ImuErrors. A reading is
//   gyro  = gyro_matrix  · ω + turn_on_gyro_bias  + vibration(gyro_vibration, t)
//   accel = accel_matrix · f + turn_on_accel_bias + vibration(accel_vibration, t)
// (ω, f: true rate and specific force, IMU frame), before ImuModel's biases and noise.
// matrix = diag(1 + scale) · axes: row i of `axes` is sensing axis i (unit, IMU frame).
struct RealizedImuErrors {
  bool active = false;  // false: every error is zero, ImuModel takes its ideal path
  Eigen::Vector3d gyro_scale = Eigen::Vector3d::Zero(), accel_scale = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyro_axes = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d accel_axes = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d gyro_matrix = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d accel_matrix = Eigen::Matrix3d::Identity();
  Eigen::Vector3d turn_on_gyro_bias = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d turn_on_accel_bias = Eigen::Vector3d::Zero();  // m/s²
  AxisVibration gyro_vibration, accel_vibration;
};

// Draws the realized errors from the seed's own stream (the draws do not depend on the
// options' values, so turning one error on changes no other). Each per-axis scale error and
// turn-on bias is ±(0.5-1.5)× its option; each sensing axis tilts by exactly the
// misalignment angle in a seeded direction; each vibration axis is 8 tones stratified over
// [f − bw/2, f + bw/2] (one tone at f when bw = 0) with RMS exactly the option's.
// Throws core::InputError for a scale error ≥ 0.5, a misalignment ≥ 45°, or a vibration
// with an amplitude but a band outside (0, rate_hz / 2).
RealizedImuErrors draw_imu_errors(const ImuErrors& errors, std::uint64_t seed, double rate_hz);

// The vibration at trajectory time t, per axis.
Eigen::Vector3d vibration(const AxisVibration& v, double t);

// The manifest's realism.truth.imu: every realized value, SI units.
nlohmann::json imu_errors_json(const RealizedImuErrors& e);

}  // namespace rmgs::sim
