#include "sim/true_calibration.hpp"

#include <cmath>

#include "core/error.hpp"
#include "sim/manifest_json.hpp"
#include "sim/noise.hpp"
#include "sim/realism.hpp"

namespace rmgs::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
// Its own stream: drawing the truth changes nothing any other effect or the noise draws.
constexpr std::uint64_t kCalibrationStream = 0x43414C4942ull;  // "CALIB"

// A unit vector uniform on the sphere: draws 3k..3k+2 of `key`.
Eigen::Vector3d unit_vector(std::uint64_t key, std::uint64_t k) {
  const Eigen::Vector3d v(hashed_normal(key, 3 * k), hashed_normal(key, 3 * k + 1),
                          hashed_normal(key, 3 * k + 2));
  return v.norm() > 1e-12 ? Eigen::Vector3d(v.normalized()) : Eigen::Vector3d::UnitZ();
}

TrueExtrinsic perturbed(const core::SE3& nominal, double rotation_deg, double translation_m,
                        std::uint64_t key, std::uint64_t first_draw) {
  if (!(std::abs(rotation_deg) < 180))
    throw core::InputError("an extrinsic rotation error must be below 180 deg");
  TrueExtrinsic e;
  e.rotation_axis = unit_vector(key, first_draw);
  e.translation_dir = unit_vector(key, first_draw + 1);
  // A zero error keeps the nominal bits (a composition with the identity would renormalize
  // the quaternion), so the ideal profile's data is exactly the old one.
  core::SO3 R = nominal.rotation();
  if (rotation_deg != 0) R = core::SO3::exp(e.rotation_axis * (rotation_deg * kDegToRad)) * R;
  Eigen::Vector3d p = nominal.translation();
  if (translation_m != 0) p += translation_m * e.translation_dir;
  e.T_imu_sensor = core::SE3(R, p);
  return e;
}

nlohmann::json extrinsic_json(const TrueExtrinsic& e) {
  nlohmann::json j = pose_json(e.T_imu_sensor);
  j["rotation_error_axis_imu"] = vector_json(e.rotation_axis);
  j["translation_error_direction_imu"] = vector_json(e.translation_dir);
  return j;
}

}  // namespace

TrueCalibration draw_true_calibration(const CalibrationErrors& errors,
                                      const core::SE3& nominal_T_imu_lidar,
                                      const core::SE3& nominal_T_imu_camera, std::uint64_t seed) {
  // A clock off by a second or more is not a calibration error (and would overflow the ns).
  if (!(std::abs(errors.lidar_time_offset_ms) < 1000 &&
        std::abs(errors.camera_time_offset_ms) < 1000))
    throw core::InputError("sensor time offsets must be below 1000 ms");
  const std::uint64_t key = derive_seed(seed, kCalibrationStream);
  TrueCalibration t;
  // Counter-based draws: LiDAR 0-1, camera 2-3, so one extrinsic's axes do not depend on
  // whether the other is perturbed.
  t.lidar = perturbed(nominal_T_imu_lidar, errors.lidar_imu_rotation_deg,
                      errors.lidar_imu_translation_m, key, 0);
  t.camera = perturbed(nominal_T_imu_camera, errors.camera_imu_rotation_deg,
                       errors.camera_imu_translation_m, key, 2);
  t.lidar_time_offset_ns =
      static_cast<sensors::TimeNs>(std::llround(errors.lidar_time_offset_ms * 1e6));
  t.camera_time_offset_ns =
      static_cast<sensors::TimeNs>(std::llround(errors.camera_time_offset_ms * 1e6));
  return t;
}

nlohmann::json true_calibration_json(const TrueCalibration& t) {
  return {{"T_imu_lidar", extrinsic_json(t.lidar)},
          {"T_imu_camera", extrinsic_json(t.camera)},
          {"lidar_time_offset_ns", t.lidar_time_offset_ns},
          {"camera_time_offset_ns", t.camera_time_offset_ns},
          {"offsets_mean", "stamp minus true capture time (IMU clock)"},
          {"yaml_lidar_time_offset_ns", -t.lidar_time_offset_ns},
          {"yaml_camera_time_offset_ns", -t.camera_time_offset_ns}};
}

}  // namespace rmgs::sim
