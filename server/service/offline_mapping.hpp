// One mapping run over a recorded bag, in-process: a reader feeds the bag's packets into a
// service::Pipeline (front-end or given poses → mapper → map actor), paced or as fast as
// the pipeline takes them, then the pipeline's finish (refinement, held-out renders). What
// rmgs-map runs; the gRPC sessions drive the same Pipeline.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "bag/dataset_config.hpp"
#include "frontend/posed_frames.hpp"
#include "sensors/sensor_config.hpp"
#include "service/pipeline.hpp"

namespace rmgs::service {

struct OfflineMappingOptions {
  std::string bag_path;
  bag::DatasetConfig dataset;
  sensors::SensorConfig rig;  // must have a camera
  // Given T_world_imu poses: no filter runs and the IMU is optional. Empty: the front-end.
  std::vector<frontend::PoseSample> poses;
  PipelineConfig pipeline;
  // Stream pacing: 0 = as fast as the pipeline takes packets; r > 0 = r × the recorded
  // rate, so the optimizer gets the time it would have live.
  double rate = 0;
  mapping::RefineBudget refine;  // both limits 0: no refinement
  double growth_period_s = 1.0;  // wall seconds between map-growth samples
};

struct LiveProgress {
  std::size_t packets = 0, packets_total = 0;
  double stream_s = 0, wall_s = 0;  // stream time fed, wall time spent
  PipelineStatus status;
};

struct OfflineMappingResult : PipelineResult {
  double total_wall_s = 0;
  double peak_rss_mib = 0;
};

// Runs the whole thing; `progress` (may be empty) is called about twice a second while the
// bag is fed, `refine_progress` (may be empty) every few seconds of the refinement. Throws
// core::InputError / core::ConfigError for bad inputs (naming them) and std::runtime_error
// when a stage failed (with its message).
OfflineMappingResult run_offline_mapping(
    const OfflineMappingOptions& options, const std::function<void(const LiveProgress&)>& progress,
    const std::function<void(const RefineProgress&)>& refine_progress = {});

}  // namespace rmgs::service
