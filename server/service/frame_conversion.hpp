// Front-end frames into the mapper's input (mapping does not include the front-end, so the
// service converts between them).
#pragma once

#include "frontend/frontend_frame.hpp"
#include "mapping/mapper.hpp"

namespace rmgs::service {

// Moves the frame's images and copies its points (position, world covariance, colour).
mapping::MapperFrame to_mapper_frame(frontend::FrontendFrame&& f);

// Re-expresses the frame in another world frame: T_world_imu ← T·T_world_imu, points
// p ← T·p, covariances C ← R C Rᵀ. T = identity leaves it untouched.
void move_to_world(const core::SE3& T_new_old, mapping::MapperFrame* f);

}  // namespace rmgs::service
