// The front-end mode of a new session: what CreateSession asks for, else the server's
// configured `frontend.mode` (config/server.yaml).
#pragma once

#include "frontend/frontend_config.hpp"
#include "rmgs/v1/slam.pb.h"

namespace rmgs::service {

// TRACKING_MODE_LIO / _LIVO as requested; UNSPECIFIED: `configured`, lio when the rig has no
// camera. Throws core::InputError for LIVO without a camera.
frontend::FrontendMode session_mode(v1::TrackingMode requested, frontend::FrontendMode configured,
                                    bool has_camera);

}  // namespace rmgs::service
