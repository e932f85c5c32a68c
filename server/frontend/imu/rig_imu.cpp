#include "frontend/imu/rig_imu.hpp"

#include <cmath>

#include "core/log.hpp"

namespace rmgs::frontend {

PropagationConfig rig_propagation(const PropagationSettings& s, const sensors::SensorConfig& rig) {
  const PropagationConfig c = resolve_propagation(s, rig.imu_noise);
  const auto& n = rig.imu_noise;
  const auto from = [](const std::optional<double>& o) { return o ? " (frontend override)" : ""; };
  spdlog::info(
      "front-end: rig '{}' IMU noise at {} Hz: accel {:.3g} m/s²/√Hz, gyro {:.3g} rad/s/√Hz",
      rig.name, n.rate_hz, n.accel_noise_density, n.gyro_noise_density);
  spdlog::info(
      "front-end: per-sample acc_cov {:.3g}{}, gyr_cov {:.3g}{}, b_acc_cov {:.3g}{}, "
      "b_gyr_cov {:.3g}{}",
      c.acc_cov, from(s.acc_cov), c.gyr_cov, from(s.gyr_cov), c.b_acc_cov, from(s.b_acc_cov),
      c.b_gyr_cov, from(s.b_gyr_cov));
  return c;
}

namespace {
const char* unit_name(sensors::AccelUnit u) {
  return u == sensors::AccelUnit::kG ? "g" : "m/s²";
}
}  // namespace

int check_imu_stream(const std::deque<sensors::ImuSample>& imu, const sensors::SensorConfig& rig) {
  int warnings = 0;
  if (imu.size() >= 2 && imu.back().stamp > imu.front().stamp) {
    const double span_s = double(imu.back().stamp - imu.front().stamp) * 1e-9;
    const double hz = double(imu.size() - 1) / span_s;
    // Beyond 10 % the per-sample variances are off by more than 10 % (chosen tolerance).
    if (std::abs(hz / rig.imu_noise.rate_hz - 1.0) > 0.1) {
      ++warnings;
      spdlog::warn(
          "front-end: the IMU runs at {:.1f} Hz but rig '{}' says rate_hz {}: its noise "
          "densities are converted at rate_hz; set the real rate in sensors.yaml",
          hz, rig.name, rig.imu_noise.rate_hz);
    }
  }
  const sensors::AccelUnit own = imu.empty() ? sensors::AccelUnit::kUnknown : imu.back().unit;
  if (own != sensors::AccelUnit::kUnknown && rig.accel_unit != sensors::AccelUnit::kUnknown &&
      own != rig.accel_unit) {
    ++warnings;
    spdlog::warn(
        "front-end: the IMU samples say their acceleration is in {}, rig '{}' says {}: "
        "the samples' unit is used",
        unit_name(own), rig.name, unit_name(rig.accel_unit));
  }
  return warnings;
}

}  // namespace rmgs::frontend
