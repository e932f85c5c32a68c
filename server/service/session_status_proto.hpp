// A session's status as the wire's v1::SessionStatus (slam.proto).
#pragma once

#include "rmgs/v1/slam.pb.h"
#include "service/pipeline.hpp"
#include "service/session_registry.hpp"

namespace rmgs::service {

v1::SessionState to_proto(PipelineState s);
v1::SessionStatus session_status_to_proto(const Session& session, const PipelineStatus& s);

}  // namespace rmgs::service
