#include "service/session_status_proto.hpp"

#include "core/remote_text.hpp"
#include "sensors/proto_conversion.hpp"

namespace rmgs::service {

v1::SessionState to_proto(PipelineState s) {
  switch (s) {
    case PipelineState::kCreated:
      return v1::SESSION_STATE_CREATED;
    case PipelineState::kInitializing:
      return v1::SESSION_STATE_INITIALIZING;
    case PipelineState::kTracking:
      return v1::SESSION_STATE_TRACKING;
    case PipelineState::kDegraded:
      return v1::SESSION_STATE_DEGRADED;
    case PipelineState::kFinishing:
      return v1::SESSION_STATE_FINISHING;
    case PipelineState::kFinished:
      return v1::SESSION_STATE_FINISHED;
    case PipelineState::kFailed:
      return v1::SESSION_STATE_FAILED;
  }
  return v1::SESSION_STATE_UNSPECIFIED;
}

v1::SessionStatus session_status_to_proto(const Session& session, const PipelineStatus& s) {
  v1::SessionStatus p;
  p.set_session_id(session.id);
  p.set_map_id(session.map_id);
  p.set_state(to_proto(s.state));
  p.set_packets_accepted(s.packets_accepted);
  p.set_packets_rejected(s.packets_rejected);
  for (const auto& [why, n] : s.rejections) {
    auto* r = p.add_rejections();
    r->set_reason(why);
    r->set_count(n);
  }
  for (const QueueStatus& q : s.queues) {
    auto* d = p.add_queues();
    d->set_name(q.name);
    d->set_depth(std::uint32_t(q.depth));
    d->set_capacity(std::uint32_t(q.capacity));
  }
  p.set_frames(s.frames);
  p.set_keyframes(std::uint32_t(s.keyframes));
  p.set_segments(std::uint32_t(s.segments));
  p.set_gaussians(s.gaussians);
  p.set_loop_closures(s.loop_closures);
  p.set_real_time_factor(s.real_time_factor);
  if (s.latest_pose) {
    p.mutable_latest_pose()->set_stamp_ns(s.latest_pose->stamp);
    *p.mutable_latest_pose()->mutable_pose() = sensors::to_proto(s.latest_pose->T_world_body);
  }
  for (const std::string& e : s.errors)
    p.add_errors(core::without_paths(e));  // sent to remote clients
  p.set_aligned_to_stored_map(false);
  p.set_sensor_time_ns(s.sensor_time_ns);
  v1::TrackingStatus* t = p.mutable_tracking();
  t->set_frames(s.tracking.frames);
  t->set_latency_p50_ms(s.tracking.p50_ms);
  t->set_latency_p90_ms(s.tracking.p90_ms);
  t->set_latency_p99_ms(s.tracking.p99_ms);
  t->set_latency_max_ms(s.tracking.max_ms);
  t->set_latency_last_ms(s.tracking.last_ms);
  t->set_frames_late(s.tracking.late);
  t->set_frames_dropped(s.tracking.dropped);
  t->set_resets(s.tracking.resets);
  t->set_shed_level(std::uint32_t(s.shedding.level));
  t->set_shed_max_level(std::uint32_t(s.shedding.max_level_reached));
  t->set_optimizer_iterations_shed(s.optimizer_iterations_shed);
  t->set_keyframes_shed(s.keyframes_shed);
  t->set_waited_on_mapper_ms(s.tracking.waited_ms);
  t->set_waits_on_mapper(s.tracking.waits);
  return p;
}

}  // namespace rmgs::service
