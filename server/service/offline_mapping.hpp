// One mapping run over a recorded bag, in-process: the front-end (or given poses) → the
// mapper → the map actor optimizing concurrently, then the optional end-of-stream refinement
// and the held-out evaluation renders. What rmgs-map runs; the streaming Pipeline of
// DESIGN.md §1 drives the same modules.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bag/dataset_config.hpp"
#include "core/se3.hpp"
#include "core/time.hpp"
#include "frontend/frontend_config.hpp"
#include "frontend/posed_frames.hpp"
#include "map/gaussians.hpp"
#include "mapping/ffm/ffm_config.hpp"
#include "mapping/map_actor.hpp"
#include "mapping/mapper.hpp"
#include "render/backend.hpp"
#include "sensors/sensor_config.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::service {

struct OfflineMappingOptions {
  std::string bag_path;
  bag::DatasetConfig dataset;
  sensors::SensorConfig rig;  // must have a camera
  // Given T_world_imu poses: no filter runs and the IMU is optional. Empty: the front-end.
  std::vector<frontend::PoseSample> poses;
  frontend::FrontendConfig frontend;
  mapping::MapperConfig mapper;
  mapping::MapActorConfig actor;
  mapping::FfmConfig ffm;  // model_path empty: no model
  render::BackendConfig render;
  // Stream pacing: 0 = as fast as the front-end goes; r > 0 = r × the recorded rate, so
  // the optimizer gets the time it would have live.
  double rate = 0;
  mapping::RefineBudget refine;  // both 0: no refinement
  // Gaussians / memory sample period (wall seconds) of the growth table.
  double growth_period_s = 1.0;
};

struct LiveProgress {
  std::size_t packets = 0, packets_total = 0;
  double stream_s = 0, wall_s = 0;  // stream time covered, wall time spent
  mapping::MapActorStats actor;
  std::uint64_t frames = 0, segments = 0;
};

struct RefineProgress {
  std::uint64_t iterations = 0;
  double seconds = 0, budget_s = 0;  // budget_s 0: by iterations only
  std::uint64_t budget_iterations = 0;
  double loss = 0;
};

struct GrowthSample {
  double wall_s = 0, stream_s = 0;
  std::size_t gaussians = 0, segments = 0;
  double rss_mib = 0;  // resident memory of the process
};

struct OfflineMappingResult {
  std::string source;        // "frontend (livo)" / "given poses"
  std::string ffm_note;      // which model, or why none runs
  std::string backend_name;  // the render backend used
  double stream_s = 0;       // recorded duration covered by the packets
  double live_wall_s = 0;    // from the first packet to the last segment applied
  double refine_wall_s = 0;
  double eval_wall_s = 0;
  double total_wall_s = 0;
  std::uint64_t packets = 0;
  mapping::MapperStats mapper;
  std::vector<mapping::SegmentReport> segments;
  mapping::MapActorStats actor;  // after refinement
  mapping::RefineReport refine;
  std::vector<GrowthSample> growth;
  storage::TumTrajectory trajectory;                       // T_world_imu per frame
  map::Gaussians gaussians;                                // the final map
  std::vector<mapping::MapActor::HeldOutRender> held_out;  // renders at training resolution
  double peak_rss_mib = 0;
};

// Runs the whole thing; `progress` (may be empty) is called about twice a second during the
// live part, `refine_progress` (may be empty) every few seconds of the refinement. Throws
// core::InputError / core::ConfigError for bad inputs (naming them) and std::runtime_error when the
// optimizer thread failed (with its message).
OfflineMappingResult run_offline_mapping(
    const OfflineMappingOptions& options, const std::function<void(const LiveProgress&)>& progress,
    const std::function<void(const RefineProgress&)>& refine_progress = {});

}  // namespace rmgs::service
