#include "service/pipeline_config.hpp"

#include "frontend/frontend_config.hpp"
#include "mapping/ffm/ffm_config.hpp"

namespace rmgs::service {

void read_pipeline_sections(const core::ConfigNode& root, PipelineConfig& pc) {
  if (auto s = root.optional_child("frontend")) pc.frontend = frontend::parse_frontend_config(*s);
  if (auto s = root.optional_child("mapping")) {
    pc.mapper = mapping::parse_mapper_config(*s);
    if (auto a = s->optional_child("actor")) pc.actor = mapping::parse_map_actor_config(*a);
    if (auto f = s->optional_child("ffm")) pc.ffm = mapping::parse_ffm_config(*f);
    s->check_no_unknown_keys();
  }
  if (auto s = root.optional_child("render")) pc.render = render::parse_backend_config(*s);
  if (auto s = root.optional_child("loop")) pc.loop = loop::parse_loop_closure_config(*s);
  if (auto s = root.optional_child("tracking")) pc.tracking = parse_tracking_first_config(*s);
}

}  // namespace rmgs::service
