#include "frontend/state.hpp"

namespace rmgs::frontend {

NavState NavState::boxplus(const StateVec& d) const {
  NavState o = *this;
  o.R_world_imu = R_world_imu.boxplus(d.segment<3>(kRot));
  o.p_world_imu += d.segment<3>(kPos);
  o.v_world += d.segment<3>(kVel);
  o.gyro_bias += d.segment<3>(kBg);
  o.accel_bias += d.segment<3>(kBa);
  o.gravity += d.segment<3>(kGrav);
  o.inv_exposure += d(kExpo);
  o.camera_rot_correction = camera_rot_correction.boxplus(d.segment<3>(kCamRot));
  o.camera_pos_correction += d.segment<3>(kCamPos);
  o.camera_time_correction_s += d(kCamTime);
  o.lidar_rot_correction = lidar_rot_correction.boxplus(d.segment<3>(kLidRot));
  o.lidar_pos_correction += d.segment<3>(kLidPos);
  return o;
}

StateVec NavState::boxminus(const NavState& other) const {
  StateVec d;
  d.segment<3>(kRot) = R_world_imu.boxminus(other.R_world_imu);
  d.segment<3>(kPos) = p_world_imu - other.p_world_imu;
  d.segment<3>(kVel) = v_world - other.v_world;
  d.segment<3>(kBg) = gyro_bias - other.gyro_bias;
  d.segment<3>(kBa) = accel_bias - other.accel_bias;
  d.segment<3>(kGrav) = gravity - other.gravity;
  d(kExpo) = inv_exposure - other.inv_exposure;
  d.segment<3>(kCamRot) = camera_rot_correction.boxminus(other.camera_rot_correction);
  d.segment<3>(kCamPos) = camera_pos_correction - other.camera_pos_correction;
  d(kCamTime) = camera_time_correction_s - other.camera_time_correction_s;
  d.segment<3>(kLidRot) = lidar_rot_correction.boxminus(other.lidar_rot_correction);
  d.segment<3>(kLidPos) = lidar_pos_correction - other.lidar_pos_correction;
  return d;
}

}  // namespace rmgs::frontend
