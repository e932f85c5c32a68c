// The rig's IMU calibration (sensors.yaml imu:) as the front-end uses it: its noise densities
// become the propagation's per-sample variances, and its rate and unit are checked against
// the stream they describe.
#pragma once

#include <deque>

#include "frontend/imu/imu_propagation.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

// resolve_propagation(settings, rig.imu_noise), logged (the rig's densities and the four
// variances in use, overrides marked): the noise decides how far the filter trusts the IMU
// against the LiDAR and the camera.
PropagationConfig rig_propagation(const PropagationSettings& settings,
                                  const sensors::SensorConfig& rig);

// Warns when the samples (in time order) run more than 10 % off the rig's rate_hz (the
// densities are converted at rate_hz) or declare an acceleration unit other than the rig's
// (a sample's own unit wins). Returns the number of warnings.
int check_imu_stream(const std::deque<sensors::ImuSample>& imu, const sensors::SensorConfig& rig);

}  // namespace rmgs::frontend
