// The pipeline's sections of a config file, shared by rmgs-server (config/server.yaml) and
// the offline tools (config/mapping.yaml): frontend:, mapping: (with actor: and ffm:),
// render:, loop: and tracking:. Each is optional (defaults otherwise) and checked by its own
// parser.
#pragma once

#include "core/config_node.hpp"
#include "service/pipeline.hpp"

namespace rmgs::service {

// Reads the sections present under `root` into `pc` (others keep their values). Throws
// core::ConfigError naming the key and file. The caller checks root's other keys.
void read_pipeline_sections(const core::ConfigNode& root, PipelineConfig& pc);

}  // namespace rmgs::service
