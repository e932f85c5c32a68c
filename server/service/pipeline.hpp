// service::Pipeline (DESIGN.md §1-2): one session's chain from sensor packets to a map,
// the one code path for gRPC sessions and the offline tools.
//
//   push() (caller's thread: gRPC handler or file reader)
//     → stream-order check (rejects counted by reason) → ingest queue (bounded)
//   front-end thread: Estimator (or given poses) → frame queue (bounded)
//   mapper thread: Mapper (keyframes, segments, cascade) → MapActor (its own thread)
//
// A full queue makes the stage before it wait, so a fast producer is slowed at push()
// (the gRPC edge then stops reading and HTTP/2 flow control pushes back on the client);
// nothing is dropped silently. finish() drains every stage, runs the refinement, renders
// the held-out views and returns the result.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/bounded_queue.hpp"
#include "frontend/frontend_config.hpp"
#include "frontend/frontend_frame.hpp"
#include "frontend/posed_frames.hpp"
#include "loop/loop_closer.hpp"
#include "mapping/ffm/ffm_config.hpp"
#include "mapping/map_actor.hpp"
#include "mapping/mapper.hpp"
#include "render/backend.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/stream_order.hpp"
#include "sensors/types.hpp"
#include "service/map_seed.hpp"
#include "service/mapping_shedding.hpp"
#include "service/tracking_monitor.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::service {

struct PipelineConfig {
  frontend::FrontendConfig frontend;
  mapping::MapperConfig mapper;
  mapping::MapActorConfig actor;
  mapping::FfmConfig ffm;  // model_path empty: no model
  render::BackendConfig render;
  loop::LoopClosureConfig loop;  // runs in mapping sessions with loop.enabled
  // Tracking first (issue 19): the mapping threads' priority and load shedding.
  TrackingFirstConfig tracking;
  // Non-empty: every loop registration's inputs are written here (service/loop_trials.hpp;
  // rmgs run --loop-trials), for rmgs-bench-loop-register.
  std::string loop_trials_dir;
  // Chosen: ~2 s of a 200 Hz IMU + 10 Hz LiDAR + 10 Hz camera stream; the queues hold
  // packets and frames, so memory stays bounded by these counts times their sizes.
  std::size_t ingest_capacity = 512;
  // The same queue's bound in bytes: a count alone lets a client's 2-million-point scans
  // fill gigabytes. Chosen: 512 packets of an Avia rig are under 100 MiB (a 24k-point scan
  // is 0.5 MiB, a JPEG 0.1 MiB), so 256 MiB never holds back real data.
  std::size_t ingest_capacity_mib = 256;
  std::size_t frame_capacity = 8;  // front-end frames waiting for the mapper (~1 s)
};

enum class PipelineState : std::uint8_t {
  kCreated,
  kInitializing,  // no frame yet (the IMU initializes, or no image has arrived)
  kTracking,
  kDegraded,  // the estimator recovered from a divergence (since the last frame)
  kFinishing,
  kFinished,
  kFailed
};
const char* to_string(PipelineState s);

struct QueueStatus {
  std::string name;
  std::size_t depth = 0, capacity = 0;
};

struct PipelineStatus {
  PipelineState state = PipelineState::kCreated;
  std::uint64_t packets_accepted = 0, packets_rejected = 0;
  std::map<std::string, std::uint64_t> rejections;  // reason → count
  std::vector<QueueStatus> queues;
  std::uint64_t frames = 0, keyframes = 0, segments = 0;
  std::size_t gaussians = 0;
  std::uint64_t optimizer_iterations = 0;
  double last_loss = 0;
  std::uint32_t loop_closures = 0;  // accepted loops
  // Wall time spent over sensor time covered so far (<= 1 keeps up); 0 before data.
  double real_time_factor = 0;
  std::optional<storage::StampedPose> latest_pose;  // T_world_imu of the latest frame
  core::TimeNs sensor_time_ns = 0;                  // stamp of the latest processed frame
  // How tracking kept up: latency from a packet's push() to the poses it completed.
  frontend::TrackingFigures tracking;
  SheddingFigures shedding;                     // the shed level now and over the session
  std::uint64_t optimizer_iterations_shed = 0;  // MapActorStats::iterations_shed
  std::uint64_t keyframes_shed = 0;             // MapperStats::keyframes_shed
  std::vector<std::string> errors;
};

struct GrowthSample {
  double wall_s = 0, stream_s = 0;
  std::size_t gaussians = 0, segments = 0;
  double rss_mib = 0;  // resident memory of the process
};

struct RefineProgress {
  std::uint64_t iterations = 0;
  double seconds = 0, budget_s = 0;  // budget_s 0: by iterations only
  std::uint64_t budget_iterations = 0;
  double loss = 0;
};

struct PipelineResult {
  std::string source;        // "frontend (livo)" / "given poses"
  std::string ffm_note;      // which model, or why none runs
  std::string backend_name;  // the render backend used
  double stream_s = 0;       // sensor time covered by the accepted packets
  double live_wall_s = 0;    // from the first push to the last segment applied
  double refine_wall_s = 0, eval_wall_s = 0;
  std::uint64_t packets = 0, rejected = 0;
  mapping::MapperStats mapper;
  frontend::TrackingFigures tracking;  // the front-end's latency, late/dropped frames, resets
  // The front-end's online camera calibration over time (empty: lio, given poses, or no
  // visual update applied).
  frontend::CameraCalibrationTrace camera_calibration;
  SheddingFigures shedding;
  std::vector<mapping::SegmentReport> segments;
  mapping::MapActorStats actor;  // after refinement
  mapping::RefineReport refine;
  std::vector<GrowthSample> growth;
  // T_world_imu per frame, with every loop correction applied: each frame keeps its
  // odometry pose relative to its segment's loopframe, attached to that loopframe's final
  // pose (without loop closure: the poses as mapped).
  storage::TumTrajectory trajectory;
  storage::TumTrajectory trajectory_as_mapped;   // the poses when each frame was mapped
  storage::TumTrajectory trajectory_frontend;    // the front-end's own (no seed move, no loops)
  loop::LoopClosureStats loop;                   // empty when loop closure did not run
  map::Gaussians gaussians;                      // the final map
  std::vector<std::uint32_t> gaussian_segments;  // segment id of each Gaussian
  std::vector<mapping::MapActor::HeldOutRender> held_out;  // at training resolution
};

// Sees every segment the mapper hands the optimizer (its initial Gaussians, its keyframes
// with images), on the mapper thread, before the optimizer gets it: e.g. for checkpoints.
using SegmentObserver = std::function<void(
    const map::Gaussians& gaussians, std::uint32_t segment_id,
    const std::vector<map::Keyframe>& keyframes, const mapping::CameraIntrinsics& intrinsics)>;

class Pipeline {
 public:
  // Given `poses` (T_world_imu samples): frames are built from them and no filter runs.
  // A rig without camera, or the front-end in lio mode (no images at its updates), tracks
  // only: no mapper, no map. Throws core::ConfigError for an unavailable render backend
  // or a bad model, std::invalid_argument for bad poses. The threads start here.
  // A non-empty `seed` continues a stored map: its segments go to the optimizer first (the
  // observer does not see them: they are stored already), new ids follow its, and the
  // session's frames are moved into the map's frame (MapSeed::T_map_first_imu). A seed
  // for a session that does not map is a core::ConfigError.
  Pipeline(const PipelineConfig& config, const sensors::SensorConfig& rig,
           std::vector<frontend::PoseSample> poses = {}, SegmentObserver observer = {},
           MapSeed seed = {});
  // Abandons a running pipeline: stops every thread (queued data is dropped).
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Accepts one packet (any thread, one at a time): false with the reason counted when it
  // breaks its stream's stamp order (the stream goes on), or after finish()/a failure.
  // Waits while the ingest queue is full. The call's start is the packet's arrival, from
  // which the latency of the poses it completes is measured.
  bool push(sensors::SensorPacket packet, std::string* reject_reason = nullptr);
  // Counts a packet the caller rejected before it could be converted (e.g. a malformed
  // wire message), so the status shows every rejection by reason.
  void count_rejection(const std::string& reason);
  // Whether the session builds a map (false: tracking only).
  bool maps() const { return actor_ != nullptr; }

  // Consistent copy, any thread.
  PipelineStatus status() const;

  // For the viewer, any thread. The map as the optimizer holds it (world frame), or
  // nullopt when the session does not map, finish() has begun (the optimizer then belongs
  // to the refinement), or the optimizer did not answer within `wait`. At most one request
  // is outstanding: a call that times out leaves it pending and the next call waits for
  // the same one, so slow calls never queue copies of the map. Throws std::runtime_error
  // when the optimizer died.
  std::optional<map::Gaussians> map_snapshot(std::chrono::milliseconds wait);
  // Current T_world_camera of every keyframe the optimizer has (loop corrections
  // applied), in keyframe id order; empty without a map.
  std::vector<core::SE3> keyframe_camera_poses() const;
  // T_world_camera of the latest frame; nullopt before it or without a camera.
  std::optional<core::SE3> current_camera_pose() const;
  // The rig's camera (size, intrinsics, T_imu_camera); nullopt without a camera.
  const std::optional<mapping::MapperCamera>& camera() const { return camera_; }
  // Map growth, sampled about every `period_s` of wall time by the mapper thread.
  void set_growth_period(double period_s) { growth_period_s_ = period_s; }

  // Drains the stages, finishes the map, runs `refine` (both limits 0: none) with
  // optional progress, renders the held-out views. Once only (std::logic_error after).
  // Throws std::runtime_error with the first stage's error when a stage failed (the
  // pipeline is then kFailed).
  PipelineResult finish(const mapping::RefineBudget& refine,
                        const std::function<void(const RefineProgress&)>& progress = {});

 private:
  class FrameSource;
  struct Arrival {
    sensors::SensorPacket packet;
    std::chrono::steady_clock::time_point at;  // when push() was called
  };
  void frontend_loop();
  void mapper_loop();
  void start_loop_closure(const PipelineConfig& config, const MapSeed& seed);
  // The loop closer's event for a segment just sent to the optimizer (mapper thread).
  void post_loopframe(std::uint32_t segment, const std::vector<map::Keyframe>& keyframes,
                      const mapping::CameraIntrinsics& in);
  storage::TumTrajectory corrected_trajectory() const;  // after the loop closer stopped
  void fail(const std::string& stage, const std::string& what);
  double wall_s() const;
  // Whether the packets arrive live (sensor time covered within about the wall time since
  // the first push): shedding protects a real-time deadline only then.
  bool stream_paced() const;

  std::optional<mapping::MapperCamera> camera_;
  std::mutex viewer_mutex_;                     // viewer_request_
  std::future<map::Gaussians> viewer_request_;  // the outstanding map_snapshot() request
  std::unique_ptr<FrameSource> source_;
  SegmentObserver observer_;
  std::unique_ptr<mapping::FfmRunner> ffm_;
  std::unique_ptr<mapping::MapActor> actor_;
  std::unique_ptr<mapping::Mapper> mapper_;
  std::string ffm_note_, backend_name_;
  // World frame change applied to every frame (mapper thread): set at the first frame
  // from the seed's T_map_first_imu, identity otherwise.
  std::optional<core::SE3> T_map_first_imu_;
  std::optional<core::SE3> T_map_session_;
  std::unique_ptr<loop::LoopCloser> loop_;
  std::mutex world_mutex_;                  // pending_world_: loop thread → mapper thread
  std::optional<core::SE3> pending_world_;  // corrections not yet applied to new frames
  core::SE3 world_applied_;                 // product of those applied (mapper thread)
  struct FrameRecord {
    core::TimeNs stamp = 0;
    core::SE3 T_mapped, T_odom;
    core::Mat6 cov_xi;                     // front-end covariance, ξ = [ρ; φ] order
    std::optional<std::uint64_t> segment;  // the segment its points went to
  };
  std::vector<FrameRecord> frames_seen_;              // mapper thread; every frame
  std::map<std::uint64_t, std::size_t> frame_index_;  // frame id → frames_seen_ slot

  sensors::StreamOrderCheck order_;  // push() side
  TrackingFirstConfig tracking_config_;
  TrackingMonitor tracking_;
  core::BoundedQueue<Arrival> ingest_;
  core::BoundedQueue<frontend::FrontendFrame> frames_;
  std::thread frontend_thread_, mapper_thread_;
  std::atomic<bool> finished_{false};
  double growth_period_s_ = 1.0;
  std::chrono::steady_clock::time_point t_start_;

  mutable std::mutex status_mutex_;
  PipelineStatus status_;
  core::TimeNs first_stamp_ = 0, last_stamp_ = 0;
  std::chrono::steady_clock::time_point first_push_;  // with first_stamp_
  bool have_stamp_ = false;
  std::vector<GrowthSample> growth_;  // mapper thread
};

}  // namespace rmgs::service
