// Conversion of raw IMU accelerations to m/s² (DESIGN.md §4: some IMUs report in g).
#pragma once

#include "sensors/types.hpp"

namespace rmgs::frontend {

// The factor that turns a reading in `unit` into m/s²: 1 for kMetersPerSecond2,
// sensors::kStandardGravity for kG, and `detected_scale` (from the IMU initializer) for
// kUnknown.
inline double accel_unit_scale(sensors::AccelUnit unit, double detected_scale) {
  switch (unit) {
    case sensors::AccelUnit::kMetersPerSecond2:
      return 1.0;
    case sensors::AccelUnit::kG:
      return sensors::kStandardGravity;
    case sensors::AccelUnit::kUnknown:
      break;
  }
  return detected_scale;
}

// The sample's specific force in m/s², IMU frame.
inline Eigen::Vector3d accel_in_mps2(const sensors::ImuSample& s, double detected_scale) {
  return s.accel * accel_unit_scale(s.unit, detected_scale);
}

}  // namespace rmgs::frontend
