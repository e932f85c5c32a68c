// JSON shapes shared by the parts of a dataset's manifest.json (manifest.cpp and the
// realism parts' "truth" objects), so a vector or a pose reads the same everywhere.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/se3.hpp"

namespace rmgs::sim {

inline nlohmann::json vector_json(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

// {"translation": [x, y, z], "rotation_wxyz": [w, x, y, z]}
inline nlohmann::json pose_json(const core::SE3& T) {
  const auto q = T.rotation().wxyz();
  return {{"translation", vector_json(T.translation())},
          {"rotation_wxyz", nlohmann::json::array({q[0], q[1], q[2], q[3]})}};
}

}  // namespace rmgs::sim
