// Front-end frames into the mapper's input (mapping does not include the front-end, so the
// service converts between them).
#pragma once

#include "frontend/frontend_frame.hpp"
#include "mapping/mapper.hpp"

namespace rmgs::service {

// Moves the frame's images and copies its points (position, world covariance, colour).
mapping::MapperFrame to_mapper_frame(frontend::FrontendFrame&& f);

}  // namespace rmgs::service
