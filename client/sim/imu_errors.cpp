#include "sim/imu_errors.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "sim/manifest_json.hpp"
#include "sim/noise.hpp"

namespace rmgs::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
// Its own stream, so the errors change nothing the white noise or random walk draw.
constexpr std::uint64_t kImuErrorStream = 0x494D55455252ull;  // "IMUERR"
constexpr int kTonesPerAxis = 8;

// ±(0.5-1.5)× magnitude per axis: "about this size", never vanishingly small.
Eigen::Vector3d signed_about(Rng& rng, double magnitude) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
    v[i] = sign * magnitude * (0.5 + rng.uniform());
  }
  return v;
}

// Rows: sensing axis i tilted by exactly `angle_rad` from e_i, towards a seeded direction
// in the plane of the other two axes.
Eigen::Matrix3d tilted_axes(Rng& rng, double angle_rad) {
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) {
    const double phi = 2 * M_PI * rng.uniform();
    if (angle_rad == 0) continue;
    Eigen::Vector3d row = Eigen::Vector3d::Unit(i) * std::cos(angle_rad);
    row += std::sin(angle_rad) * (std::cos(phi) * Eigen::Vector3d::Unit((i + 1) % 3) +
                                  std::sin(phi) * Eigen::Vector3d::Unit((i + 2) % 3));
    axes.row(i) = row.transpose();
  }
  return axes;
}

// Tones stratified over the band (one per 1/8 of it, jittered within its middle half), so
// no two are closer than bw/16 and the RMS over a few seconds is the requested one.
AxisVibration tones(Rng& rng, double rms, double centre_hz, double bandwidth_hz) {
  AxisVibration v;
  const int n = bandwidth_hz > 0 ? kTonesPerAxis : 1;
  for (auto& axis : v) {
    for (int k = 0; k < kTonesPerAxis; ++k) {
      const double jitter = rng.uniform(), phase = 2 * M_PI * rng.uniform();
      if (rms == 0 || k >= n) continue;
      VibrationTone t;
      t.amplitude = rms * std::sqrt(2.0 / n);  // n tones of distinct frequency: RMS = rms
      t.frequency_hz =
          n == 1 ? centre_hz
                 : centre_hz - bandwidth_hz / 2 + (k + 0.25 + 0.5 * jitter) * bandwidth_hz / n;
      t.phase_rad = phase;
      axis.push_back(t);
    }
  }
  return v;
}

void validate(const ImuErrors& e, double rate_hz) {
  if (!(e.accel_scale_error < 0.5 && e.gyro_scale_error < 0.5))
    throw core::InputError("imu scale errors must be below 0.5 (50 %)");
  if (!(e.axis_misalignment_deg < 45))
    throw core::InputError("imu.axis_misalignment_deg must be below 45");
  const bool vibrates = e.vibration_accel_rms_mps2 > 0 || e.vibration_gyro_rms_dps > 0;
  const double lo = e.vibration_frequency_hz - e.vibration_bandwidth_hz / 2;
  const double hi = e.vibration_frequency_hz + e.vibration_bandwidth_hz / 2;
  if (vibrates && !(lo > 0 && hi < rate_hz / 2)) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  "imu vibration band [%g, %g] Hz must lie inside (0, %g) Hz (the IMU's Nyquist "
                  "band; set imu.vibration_frequency_hz and imu.vibration_bandwidth_hz)",
                  lo, hi, rate_hz / 2);
    throw core::InputError(msg);
  }
}

nlohmann::json rows(const Eigen::Matrix3d& m) {
  return nlohmann::json::array(
      {vector_json(m.row(0)), vector_json(m.row(1)), vector_json(m.row(2))});
}

nlohmann::json tones_json(const AxisVibration& v) {
  nlohmann::json axes = nlohmann::json::array();
  for (const auto& axis : v) {
    nlohmann::json a = nlohmann::json::array();
    for (const VibrationTone& t : axis)
      a.push_back({{"amplitude", t.amplitude},
                   {"frequency_hz", t.frequency_hz},
                   {"phase_rad", t.phase_rad}});
    axes.push_back(a);
  }
  return axes;
}

}  // namespace

RealizedImuErrors draw_imu_errors(const ImuErrors& e, std::uint64_t seed, double rate_hz) {
  validate(e, rate_hz);
  Rng rng(derive_seed(seed, kImuErrorStream));
  RealizedImuErrors r;
  // Every draw is made whatever the options, in a fixed order: an option scales its values
  // and moves no other's.
  r.gyro_scale = signed_about(rng, e.gyro_scale_error);
  r.accel_scale = signed_about(rng, e.accel_scale_error);
  r.gyro_axes = tilted_axes(rng, e.axis_misalignment_deg * kDegToRad);
  r.accel_axes = tilted_axes(rng, e.axis_misalignment_deg * kDegToRad);
  r.turn_on_gyro_bias = signed_about(rng, e.turn_on_gyro_bias_dps * kDegToRad);
  r.turn_on_accel_bias = signed_about(rng, e.turn_on_accel_bias_mps2);
  const double f = e.vibration_frequency_hz, bw = e.vibration_bandwidth_hz;
  r.gyro_vibration = tones(rng, e.vibration_gyro_rms_dps * kDegToRad, f, bw);
  r.accel_vibration = tones(rng, e.vibration_accel_rms_mps2, f, bw);
  r.gyro_matrix = (Eigen::Vector3d::Ones() + r.gyro_scale).asDiagonal() * r.gyro_axes;
  r.accel_matrix = (Eigen::Vector3d::Ones() + r.accel_scale).asDiagonal() * r.accel_axes;
  r.active = e.accel_scale_error != 0 || e.gyro_scale_error != 0 || e.axis_misalignment_deg != 0 ||
             e.turn_on_gyro_bias_dps != 0 || e.turn_on_accel_bias_mps2 != 0 ||
             e.vibration_accel_rms_mps2 != 0 || e.vibration_gyro_rms_dps != 0;
  return r;
}

Eigen::Vector3d vibration(const AxisVibration& v, double t) {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i)
    for (const VibrationTone& tone : v[i])
      out[i] += tone.amplitude * std::sin(2 * M_PI * tone.frequency_hz * t + tone.phase_rad);
  return out;
}

nlohmann::json imu_errors_json(const RealizedImuErrors& e) {
  return {{"reading", "matrix * true + turn_on_bias + vibration(t), before bias walk and noise"},
          {"gyro_scale_factors", vector_json(Eigen::Vector3d::Ones() + e.gyro_scale)},
          {"accel_scale_factors", vector_json(Eigen::Vector3d::Ones() + e.accel_scale)},
          {"gyro_sensing_axes_imu", rows(e.gyro_axes)},
          {"accel_sensing_axes_imu", rows(e.accel_axes)},
          {"gyro_matrix", rows(e.gyro_matrix)},
          {"accel_matrix", rows(e.accel_matrix)},
          {"turn_on_gyro_bias_radps", vector_json(e.turn_on_gyro_bias)},
          {"turn_on_accel_bias_mps2", vector_json(e.turn_on_accel_bias)},
          {"gyro_vibration_radps", tones_json(e.gyro_vibration)},
          {"accel_vibration_mps2", tones_json(e.accel_vibration)}};
}

}  // namespace rmgs::sim
