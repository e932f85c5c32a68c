#include "sim/imu_model.hpp"

#include <cmath>

namespace rmgs::sim {

Eigen::Vector3d specific_force(const TrajectoryState& s) {
  return s.T_world_imu.rotation().inverse() * (s.acceleration - kGravityWorld);
}

ImuModel::ImuModel(const ImuParams& params, std::uint64_t seed, bool noise_free,
                   const ImuErrors& errors)
    : params_(params),
      noise_free_(noise_free),
      errors_(draw_imu_errors(errors, seed, params.rate_hz)),
      rng_(derive_seed(seed, 0x494D55 /* "IMU" */)),
      bg_(noise_free ? Eigen::Vector3d::Zero() : params.initial_gyro_bias),
      ba_(noise_free ? Eigen::Vector3d::Zero() : params.initial_accel_bias) {}

Eigen::Vector3d ImuModel::gaussian3() {
  const double x = rng_.normal(), y = rng_.normal(), z = rng_.normal();
  return {x, y, z};
}

sensors::ImuSample ImuModel::measure(const TrajectoryState& s, sensors::TimeNs stamp) {
  Eigen::Vector3d gyro = s.angular_velocity;
  Eigen::Vector3d accel = specific_force(s);
  if (errors_.active) {  // skipped entirely when ideal: not even a multiplication by I
    gyro = errors_.gyro_matrix * gyro + errors_.turn_on_gyro_bias +
           vibration(errors_.gyro_vibration, s.t);
    accel = errors_.accel_matrix * accel + errors_.turn_on_accel_bias +
            vibration(errors_.accel_vibration, s.t);
  }
  if (!noise_free_) {
    const auto& n = params_.noise;
    const double sqrt_rate = std::sqrt(params_.rate_hz);
    if (!first_) {
      bg_ += gaussian3() * (n.gyro_bias_random_walk / sqrt_rate);
      ba_ += gaussian3() * (n.accel_bias_random_walk / sqrt_rate);
    }
    gyro += bg_ + gaussian3() * (n.gyro_noise_density * sqrt_rate);
    accel += ba_ + gaussian3() * (n.accel_noise_density * sqrt_rate);
  }
  first_ = false;
  sensors::ImuSample out;
  out.stamp = stamp;
  out.gyro = gyro;
  if (params_.report_in_g) {
    out.accel = accel / sensors::kStandardGravity;
    out.unit = sensors::AccelUnit::kG;
  } else {
    out.accel = accel;
    out.unit = sensors::AccelUnit::kMetersPerSecond2;
  }
  return out;
}

}  // namespace rmgs::sim
