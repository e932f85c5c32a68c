// Moving Gaussians and keyframes rigidly (a loop correction or a change of world frame, world ←
// world): means p → R p + t, rotations q → q_T ⊗ q; scales, opacities and colours keep (SH stay in
// the Gaussians' own frame, as the rasterizer evaluates them along world view directions,
// so a rotation of the scene leaves them slightly off for degree > 0; the optimizer
// absorbs that). Header-only, like the container.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/se3.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"

namespace rmgs::map {

template <typename T>
void rigid_transform(GaussiansT<T>& g, const core::SE3& X) {
  const Eigen::Matrix<T, 3, 3> R = X.rotation().matrix().cast<T>();
  const Eigen::Matrix<T, 3, 1> t = X.translation().cast<T>();
  const Eigen::Quaternion<T> qX = X.rotation().quaternion().cast<T>();
  for (std::size_t i = 0; i < g.size(); ++i) {
    g.means[i] = R * g.means[i] + t;
    const auto& r = g.rotations[i];
    const Eigen::Quaternion<T> q = qX * Eigen::Quaternion<T>(r[0], r[1], r[2], r[3]);
    g.rotations[i] = {q.w(), q.x(), q.y(), q.z()};
  }
}

// A keyframe's poses moved the same way: T_world_imu and T_world_camera ← X · T.
inline void rigid_transform(Keyframe& k, const core::SE3& X) {
  k.T_world_imu = X * k.T_world_imu;
  k.T_world_camera = X * k.T_world_camera;
}

inline void rigid_transform(std::vector<Keyframe>& keyframes, const core::SE3& X) {
  for (Keyframe& k : keyframes)
    rigid_transform(k, X);
}

}  // namespace rmgs::map
