// Logging goes through spdlog; this sets the process-wide format and level once.
#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace rmgs::core {

// `level` is one of trace, debug, info, warn, error, off; throws ConfigError otherwise.
// Messages go to stderr so tools can keep stdout for their results.
void init_logging(const std::string& level = "info");

}  // namespace rmgs::core
