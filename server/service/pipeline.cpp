#include "service/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <stdexcept>
#include <utility>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/process_memory.hpp"
#include "core/thread_priority.hpp"
#include "frontend/estimator.hpp"
#include "loop/source_set.hpp"
#include "mapping/ffm/ffm_runner.hpp"
#include "sensors/packet_error.hpp"
#include "service/frame_conversion.hpp"
#include "service/loop_trials.hpp"
#include "service/mapping_arena.hpp"
#include "service/worker_pool.hpp"

namespace rmgs::service {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

mapping::MapperCamera mapper_camera(const sensors::SensorConfig& rig) {
  mapping::MapperCamera c;
  c.width = int(rig.camera.width);
  c.height = int(rig.camera.height);
  c.intrinsics = {rig.camera.fx, rig.camera.fy, rig.camera.cx, rig.camera.cy};
  c.T_imu_camera = rig.T_imu_camera;
  return c;
}

}  // namespace

const char* to_string(PipelineState s) {
  switch (s) {
    case PipelineState::kCreated:
      return "created";
    case PipelineState::kInitializing:
      return "initializing";
    case PipelineState::kTracking:
      return "tracking";
    case PipelineState::kDegraded:
      return "degraded";
    case PipelineState::kFinishing:
      return "finishing";
    case PipelineState::kFinished:
      return "finished";
    case PipelineState::kFailed:
      return "failed";
  }
  return "?";
}

// The front-end or the given poses, behind one interface (front-end thread only).
class Pipeline::FrameSource {
 public:
  FrameSource(const frontend::FrontendConfig& c, const sensors::SensorConfig& rig,
              std::vector<frontend::PoseSample> poses) {
    if (poses.empty())
      est_ = std::make_unique<frontend::Estimator>(c, rig);
    else
      posed_ = std::make_unique<frontend::PosedFrameBuilder>(c, rig, std::move(poses));
  }
  void push(const sensors::SensorPacket& p, std::vector<frontend::FrontendFrame>* out) {
    est_ ? est_->push(p, out) : posed_->push(p, out);
  }
  void finish(std::vector<frontend::FrontendFrame>* out) {
    est_ ? est_->finish(out) : posed_->finish(out);
  }
  std::string name() const {
    return est_ ? std::string("frontend (") + frontend::to_string(est_->mode()) + ")"
                : "given poses";
  }
  std::uint64_t recoveries() const { return est_ ? est_->status().recoveries : 0; }
  std::uint64_t images_dropped() const { return est_ ? est_->status().images_dropped : 0; }
  frontend::CameraCalibrationTrace camera_calibration() const {
    return est_ ? est_->calibration_trace() : frontend::CameraCalibrationTrace();
  }
  // Why the stream gave no frame, for the error.
  std::string no_frame_reason() const {
    if (est_)
      return est_->status().initialized
                 ? "the front-end made no frame"
                 : "the IMU never initialized: " + est_->status().init_message;
    return "no frame could be built from the given poses (" + posed_->status().last_skip + ")";
  }

 private:
  std::unique_ptr<frontend::Estimator> est_;
  std::unique_ptr<frontend::PosedFrameBuilder> posed_;
};

Pipeline::Pipeline(const PipelineConfig& config, const sensors::SensorConfig& rig,
                   std::vector<frontend::PoseSample> poses, SegmentObserver observer, MapSeed seed)
    : observer_(std::move(observer)),
      T_map_first_imu_(seed.T_map_first_imu),
      tracking_config_(config.tracking),
      tracking_(config.tracking),
      ingest_(config.ingest_capacity, config.ingest_capacity_mib << 20,
              [](const Arrival& a) { return sensors::packet_bytes(a.packet); }),
      frames_(config.frame_capacity),
      t_start_(Clock::now()) {
  // Every TBB worker created at this thread's priority, before any mapping thread is niced.
  start_worker_pool();
  // Mapping needs images: a LiDAR-only rig, or the front-end in lio mode (updates at scan
  // ends, no image), tracks only.
  const bool maps =
      rig.has_camera && !(poses.empty() && config.frontend.mode == frontend::FrontendMode::kLio);
  if (rig.has_camera) camera_ = mapper_camera(rig);
  source_ = std::make_unique<FrameSource>(config.frontend, rig, std::move(poses));
  if (!maps && !seed.empty())
    throw core::ConfigError(
        "extending a stored map needs a mapping session (a camera, and not the lio mode)");
  if (!maps) {
    ffm_note_ = "tracking only (no camera frames to map)";
    backend_name_ = "none";
  } else {
    const bool wants_model = config.mapper.variant == mapping::InitVariant::kFull ||
                             config.mapper.variant == mapping::InitVariant::kNoPca;
    if (wants_model) ffm_ = mapping::make_ffm_runner(config.ffm);
    ffm_note_ = ffm_ ? "model " + config.ffm.model_path
                     : (wants_model ? "no model configured: the model branch never applies"
                                    : "model branch off by the init variant");
    std::unique_ptr<render::Backend> backend = render::make_backend(config.render);
    backend_name_ = backend->name();
    actor_ = std::make_unique<mapping::MapActor>(std::move(backend), config.actor);
    mapper_ = std::make_unique<mapping::Mapper>(
        config.mapper, mapper_camera(rig), ffm_.get(),
        [this](map::Gaussians g, std::uint32_t id, std::vector<map::Keyframe> kfs,
               const mapping::CameraIntrinsics& in) {
          if (observer_) observer_(g, id, kfs, in);
          if (loop_) post_loopframe(id, kfs, in);  // queued: handled after this insert
          actor_->insert_segment(std::move(g), id, std::move(kfs), in);
        });
    if (config.loop.enabled) start_loop_closure(config, seed);
    if (!seed.empty()) {
      map::Gaussians stored(seed.segments.front().gaussians.sh_degree);
      for (const SeedSegment& sg : seed.segments)
        stored.append(sg.gaussians);
      mapper_->continue_map(stored, seed.next_keyframe_id, seed.next_segment_id);
      for (SeedSegment& sg : seed.segments) {
        // A segment without training views still renders; the actor wants a camera anyway.
        const mapping::CameraIntrinsics in =
            sg.intrinsics.fx > 0 ? sg.intrinsics : mapping::CameraIntrinsics{1, 1, 0, 0};
        actor_->insert_segment(std::move(sg.gaussians), sg.id, std::move(sg.keyframes), in);
      }
    }
  }
  status_.state = PipelineState::kInitializing;
  if (actor_)
    actor_->start(mapping_thread_entry("optimizer", tracking_config_.mapping_nice,
                                       tracking_config_.mapping_threads));
  frontend_thread_ = std::thread([this] { frontend_loop(); });
  mapper_thread_ = std::thread([this] {
    core::enter_thread(mapping_thread_entry("mapper", tracking_config_.mapper_nice,
                                            tracking_config_.mapping_threads),
                       [this] { mapper_loop(); });
  });
}

Pipeline::~Pipeline() {
  ingest_.close();
  frames_.close();
  if (frontend_thread_.joinable()) frontend_thread_.join();
  if (mapper_thread_.joinable()) mapper_thread_.join();
  // Before the optimizer: the loop closer may be waiting for a snapshot from it.
  if (loop_) loop_->stop();
  if (actor_) actor_->stop();
}

bool Pipeline::stream_paced() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  if (!have_stamp_) return true;
  return live_paced(double(last_stamp_ - first_stamp_) * 1e-9, seconds_since(first_push_));
}

double Pipeline::wall_s() const {
  return seconds_since(t_start_);
}

void Pipeline::fail(const std::string& stage, const std::string& what) {
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_.errors.push_back(stage + ": " + what);
    status_.state = PipelineState::kFailed;
  }
  // Unblock the other stages; finish() reports the error.
  ingest_.close();
  frames_.close();
}

bool Pipeline::push(sensors::SensorPacket packet, std::string* reject_reason) {
  const Clock::time_point arrival = Clock::now();
  const auto reject = [&](const std::string& why) {
    std::lock_guard<std::mutex> lock(status_mutex_);
    ++status_.packets_rejected;
    ++status_.rejections[why];
    if (reject_reason) *reject_reason = why;
    return false;
  };
  if (finished_) return reject("session finished");
  try {
    order_.check(packet);
  } catch (const sensors::PacketError& e) {
    return reject(e.what());
  }
  const core::TimeNs s = sensors::packet_stamp(packet);
  if (!ingest_.push({std::move(packet), arrival}))
    return reject(status().state == PipelineState::kFailed ? "pipeline failed"
                                                           : "session finished");
  std::lock_guard<std::mutex> lock(status_mutex_);
  ++status_.packets_accepted;
  if (!have_stamp_) {
    first_stamp_ = s;
    first_push_ = arrival;
  }
  have_stamp_ = true;
  last_stamp_ = std::max(last_stamp_, s);
  return true;
}

void Pipeline::count_rejection(const std::string& reason) {
  std::lock_guard<std::mutex> lock(status_mutex_);
  ++status_.packets_rejected;
  ++status_.rejections[reason];
}

void Pipeline::frontend_loop() {
  try {
    std::vector<frontend::FrontendFrame> out;
    std::uint64_t recoveries = 0, emitted = 0;
    const auto forward = [&] {
      for (frontend::FrontendFrame& f : out) {
        // Only a full queue is a wait on the mapper: a push that merely lost the CPU for a
        // moment (the mapper woken on the other core) is not counted as one.
        if (!frames_.try_push(f)) {
          const auto t = Clock::now();
          if (!frames_.push(std::move(f))) break;  // closed: a later stage failed
          tracking_.frame_wait(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
        }
        ++emitted;
      }
      out.clear();
    };
    while (auto p = ingest_.pop()) {
      source_->push(p->packet, &out);
      if (out.empty()) continue;
      const double latency_ms =
          std::chrono::duration<double, std::milli>(Clock::now() - p->at).count();
      const bool paced = stream_paced();
      int level = 0;
      for (const frontend::FrontendFrame& f : out)
        level = tracking_.frame_out(f.stamp, latency_ms, paced);
      if (actor_) actor_->set_idle_slots(level);
      tracking_.set_counts(source_->images_dropped(), source_->recoveries());
      const bool degraded = source_->recoveries() > recoveries;
      recoveries = source_->recoveries();
      {
        std::lock_guard<std::mutex> lock(status_mutex_);
        if (status_.state == PipelineState::kInitializing ||
            status_.state == PipelineState::kTracking || status_.state == PipelineState::kDegraded)
          status_.state = degraded ? PipelineState::kDegraded : PipelineState::kTracking;
      }
      forward();
    }
    if (status().state != PipelineState::kFailed) {
      source_->finish(&out);
      forward();
      if (emitted == 0) fail("front-end", source_->no_frame_reason());
    }
  } catch (const std::exception& e) {
    fail("front-end", e.what());
  }
  tracking_.set_counts(source_->images_dropped(), source_->recoveries());
  if (actor_) actor_->set_idle_slots(0);  // no tracking left to make room for
  frames_.close();
}

void Pipeline::mapper_loop() {
  try {
    double next_growth = 0;
    while (auto f = frames_.pop()) {
      if (!T_map_session_)
        T_map_session_ =
            T_map_first_imu_ ? *T_map_first_imu_ * f->T_world_imu.inverse() : core::SE3();
      {
        // A loop correction since the last frame: new frames, and what the mapper holds
        // for segments not yet sent, move into the corrected frame.
        std::lock_guard<std::mutex> lock(world_mutex_);
        if (pending_world_) {
          T_map_session_ = *pending_world_ * *T_map_session_;
          world_applied_ = *pending_world_ * world_applied_;
          if (mapper_) mapper_->move_world(*pending_world_);
          pending_world_.reset();
        }
      }
      FrameRecord rec;
      rec.stamp = f->stamp;
      rec.T_odom = f->T_world_imu;
      // [δθ, δp] (the filter's order) → ξ = [ρ; φ] (se3.hpp's).
      rec.cov_xi.topLeftCorner<3, 3>() = f->pose_cov.bottomRightCorner<3, 3>();
      rec.cov_xi.bottomRightCorner<3, 3>() = f->pose_cov.topLeftCorner<3, 3>();
      rec.cov_xi.topRightCorner<3, 3>() = f->pose_cov.bottomLeftCorner<3, 3>();
      rec.cov_xi.bottomLeftCorner<3, 3>() = f->pose_cov.topRightCorner<3, 3>();
      const std::uint64_t frame_id = f->frame_id;
      mapping::MapperFrame m = to_mapper_frame(std::move(*f));
      move_to_world(*T_map_session_, &m);
      const storage::StampedPose pose{m.stamp, m.T_world_imu};
      rec.T_mapped = m.T_world_imu;
      frame_index_[frame_id] = frames_seen_.size();
      frames_seen_.push_back(rec);
      if (mapper_) {
        mapper_->set_keyframe_gap_scale(1 + tracking_.level());
        mapper_->add(std::move(m));
        frames_seen_.back().segment = mapper_->open_segment_id();
      }
      const double wall = wall_s();
      std::lock_guard<std::mutex> lock(status_mutex_);
      ++status_.frames;
      if (mapper_) {
        status_.keyframes = mapper_->stats().keyframes;
        status_.segments = mapper_->stats().segments;
        status_.keyframes_shed = mapper_->stats().keyframes_shed;
      }
      status_.latest_pose = pose;
      status_.sensor_time_ns = pose.stamp;
      if (actor_ && wall >= next_growth) {
        const mapping::MapActorStats as = actor_->stats();
        growth_.push_back({wall, have_stamp_ ? double(pose.stamp - first_stamp_) * 1e-9 : 0.0,
                           as.gaussians, as.segments, core::resident_mib()});
        next_growth = wall + growth_period_s_;
      }
    }
    if (status().state == PipelineState::kFailed) return;
    if (mapper_) mapper_->finish();
  } catch (const std::exception& e) {
    fail("mapper", e.what());
  }
}

PipelineStatus Pipeline::status() const {
  PipelineStatus s;
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    s = status_;
    const double stream = have_stamp_ ? double(last_stamp_ - first_stamp_) * 1e-9 : 0.0;
    s.real_time_factor = stream > 0 ? wall_s() / stream : 0.0;
  }
  s.queues = {{"ingest", ingest_.size(), ingest_.capacity()},
              {"frames", frames_.size(), frames_.capacity()}};
  s.tracking = tracking_.tracking();
  s.shedding = tracking_.shedding();
  if (!actor_) return s;
  const mapping::MapActorStats a = actor_->stats();
  s.optimizer_iterations_shed = a.iterations_shed;
  s.gaussians = a.gaussians;
  s.optimizer_iterations = a.iterations + a.refine_iterations;
  s.last_loss = a.refine_iterations > 0 ? a.refine_last_loss : a.last_loss;
  if (!a.error.empty()) s.errors.push_back("optimizer: " + a.error);
  if (loop_) {
    const loop::LoopClosureStats l = loop_->stats();
    s.loop_closures = std::uint32_t(l.accepted);
    if (!l.error.empty()) s.errors.push_back("loop closure: " + l.error);
  }
  return s;
}

std::optional<map::Gaussians> Pipeline::map_snapshot(std::chrono::milliseconds wait) {
  if (!actor_) return std::nullopt;
  std::lock_guard<std::mutex> lock(viewer_mutex_);
  if (!viewer_request_.valid()) {
    // After finish() began, a new request could wait for the whole refinement.
    if (finished_) return std::nullopt;
    viewer_request_ = actor_->request_snapshot();
  }
  if (viewer_request_.wait_for(wait) != std::future_status::ready) return std::nullopt;
  return viewer_request_.get();  // leaves the future invalid: the next call asks anew
}

std::vector<core::SE3> Pipeline::keyframe_camera_poses() const {
  std::vector<core::SE3> out;
  if (!actor_) return out;
  for (const auto& [id, T] : actor_->keyframe_poses())
    out.push_back(T);
  return out;
}

std::optional<core::SE3> Pipeline::current_camera_pose() const {
  if (!camera_) return std::nullopt;
  std::lock_guard<std::mutex> lock(status_mutex_);
  if (!status_.latest_pose) return std::nullopt;
  return status_.latest_pose->T_world_body * camera_->T_imu_camera;
}

PipelineResult Pipeline::finish(const mapping::RefineBudget& refine,
                                const std::function<void(const RefineProgress&)>& progress) {
  if (finished_.exchange(true)) throw std::logic_error("Pipeline::finish called twice");
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (status_.state != PipelineState::kFailed) status_.state = PipelineState::kFinishing;
  }
  ingest_.close();
  frontend_thread_.join();
  mapper_thread_.join();
  const auto raise_if_failed = [&] {
    const PipelineStatus s = status();
    if (s.state == PipelineState::kFailed || !s.errors.empty()) {
      std::lock_guard<std::mutex> lock(status_mutex_);
      status_.state = PipelineState::kFailed;
      throw std::runtime_error(s.errors.empty() ? "pipeline failed" : s.errors.front());
    }
  };
  raise_if_failed();
  PipelineResult res;
  res.source = source_->name();
  res.tracking = tracking_.tracking();
  res.camera_calibration = source_->camera_calibration();  // the front-end thread has ended
  res.shedding = tracking_.shedding();
  res.ffm_note = ffm_note_;
  res.backend_name = backend_name_;
  if (actor_) {
    try {
      actor_->request_snapshot().get();  // every segment applied (rethrows a failure)
    } catch (const std::exception& e) {
      fail("optimizer", e.what());
    }
  }
  raise_if_failed();
  res.live_wall_s = wall_s();
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    res.stream_s = have_stamp_ ? double(last_stamp_ - first_stamp_) * 1e-9 : 0.0;
    res.packets = status_.packets_accepted;
    res.rejected = status_.packets_rejected;
  }
  if (loop_) {  // every segment's loop query done before the optimizer stops
    loop_->drain();
    loop_->stop();
    res.loop = loop_->stats();
  }
  res.trajectory_as_mapped.reserve(frames_seen_.size());
  res.trajectory_frontend.reserve(frames_seen_.size());
  for (const FrameRecord& r : frames_seen_) {
    res.trajectory_as_mapped.push_back({r.stamp, r.T_mapped});
    res.trajectory_frontend.push_back({r.stamp, r.T_odom});
  }
  res.trajectory = loop_ ? corrected_trajectory() : res.trajectory_as_mapped;
  if (!actor_) {  // tracking only
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_.state = PipelineState::kFinished;
    return res;
  }
  actor_->stop();
  const mapping::MapActorStats live = actor_->stats();
  growth_.push_back(
      {res.live_wall_s, res.stream_s, live.gaussians, live.segments, core::resident_mib()});

  if (refine.iterations > 0 || refine.seconds > 0) {
    // In chunks of at most 2 s, so progress can be shown; the budget is the whole's.
    const auto t = Clock::now();
    RefineProgress rp;
    rp.budget_s = refine.seconds;
    rp.budget_iterations = refine.iterations;
    for (;;) {
      mapping::RefineBudget chunk = refine;
      const double left_s = refine.seconds > 0 ? refine.seconds - seconds_since(t) : 2.0;
      if (refine.seconds > 0 && left_s <= 0) break;
      if (refine.iterations > 0) {
        if (rp.iterations >= refine.iterations) break;
        chunk.iterations = refine.iterations - rp.iterations;
      }
      chunk.seconds = std::min(2.0, left_s);
      const mapping::RefineReport c = actor_->refine(chunk);
      if (c.iterations == 0) break;  // nothing to train
      if (rp.iterations == 0) res.refine.first_loss = c.first_loss;
      rp.iterations += c.iterations;
      rp.loss = c.last_loss;
      rp.seconds = seconds_since(t);
      if (progress) progress(rp);
    }
    res.refine.iterations = rp.iterations;
    res.refine.last_loss = rp.loss;
    res.refine.seconds = res.refine_wall_s = seconds_since(t);
  }
  const auto t_eval = Clock::now();
  res.held_out = actor_->render_held_out();
  res.gaussians = actor_->snapshot_now();
  res.gaussian_segments = actor_->segment_ids_now();
  res.eval_wall_s = seconds_since(t_eval);
  res.actor = actor_->stats();
  res.mapper = mapper_->stats();
  res.segments = mapper_->segment_reports();
  res.growth = std::move(growth_);
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_.state = PipelineState::kFinished;
  }
  return res;
}

void Pipeline::start_loop_closure(const PipelineConfig& config, const MapSeed& seed) {
  loop::MapAccess access;
  access.snapshot = [this] {
    mapping::MapActor::SegmentedSnapshot s = actor_->request_segmented_snapshot().get();
    return loop::MapAccess::Snapshot{std::move(s.gaussians), std::move(s.segment_ids)};
  };
  access.correct_segment = [this](std::uint32_t segment, const core::SE3& T) {
    actor_->apply_correction(segment, T);
  };
  const double radius = config.mapper.insertion.radius_m;
  access.deduplicate_segment = [this, radius](std::uint32_t segment) {
    actor_->deduplicate_segment(segment, radius);
  };
  access.correct_world = [this](const core::SE3& T) {
    std::lock_guard<std::mutex> lock(world_mutex_);
    pending_world_ = pending_world_ ? T * *pending_world_ : T;
  };
  if (!config.loop_trials_dir.empty())
    access.observe_trial = [dir = config.loop_trials_dir, n = std::size_t(0)](
                               const loop::LoopTrial& t) mutable { write_loop_trial(dir, ++n, t); };
  loop_ = std::make_unique<loop::LoopCloser>(config.loop, std::move(access));
  for (const SeedSegment& sg : seed.segments) {
    loop::LoopframeEvent e;
    e.segment_id = sg.id;
    for (const map::Keyframe& k : sg.keyframes) {
      if (k.held_out) continue;
      map::Keyframe pose_only = k;
      pose_only.rgb.clear();
      pose_only.depth.clear();
      e.keyframes.push_back(std::move(pose_only));
    }
    const auto lf = std::find_if(sg.keyframes.begin(), sg.keyframes.end(),
                                 [](const map::Keyframe& k) { return k.is_loopframe; });
    if (lf == sg.keyframes.end()) continue;  // no opening loopframe stored: not a node
    e.loopframe_id = lf->id;
    e.stamp = lf->stamp;
    e.T_world_imu = e.T_odom_imu = lf->T_world_imu;
    e.intrinsics = {sg.intrinsics.fx, sg.intrinsics.fy, sg.intrinsics.cx, sg.intrinsics.cy};
    loop_->add_stored(e);
  }
  loop_->start(mapping_thread_entry("loop closure", tracking_config_.mapping_nice,
                                    tracking_config_.mapping_threads));
}

void Pipeline::post_loopframe(std::uint32_t segment, const std::vector<map::Keyframe>& keyframes,
                              const mapping::CameraIntrinsics& in) {
  loop::LoopframeEvent e;
  e.segment_id = segment;
  e.intrinsics = {in.fx, in.fy, in.cx, in.cy};
  const map::Keyframe* opening = nullptr;
  for (const map::Keyframe& k : keyframes) {
    if (k.held_out) continue;
    if (k.is_loopframe && !opening) opening = &k;
    map::Keyframe pose_only;
    pose_only.id = k.id;
    pose_only.frame_id = k.frame_id;
    pose_only.stamp = k.stamp;
    pose_only.T_world_imu = k.T_world_imu;
    pose_only.T_world_camera = k.T_world_camera;
    pose_only.width = k.width;
    pose_only.height = k.height;
    pose_only.segment_id = segment;
    e.keyframes.push_back(std::move(pose_only));
  }
  if (!opening) return;  // not opened by a loopframe: no node for it
  // The registration source without SH (geometry only), thinned here so the event is small.
  const map::Gaussians& all = mapper_->last_candidates();
  std::vector<std::size_t> idx(all.size());
  for (std::size_t i = 0; i < idx.size(); ++i)
    idx[i] = i;
  idx = loop::thin_by_voxel(all, idx, loop_->config().voxel_m);
  e.source = map::Gaussians(0);
  for (const std::size_t i : idx)
    e.source.push_back(all.means[i], all.log_scales[i], all.rotations[i], all.opacity_logits[i],
                       {});
  e.world_applied = world_applied_;
  e.loopframe_id = opening->id;
  e.stamp = opening->stamp;
  e.T_world_imu = opening->T_world_imu;
  const auto it = frame_index_.find(opening->frame_id);
  if (it == frame_index_.end()) return;
  e.T_odom_imu = frames_seen_[it->second].T_odom;
  e.odometry_covariance = frames_seen_[it->second].cov_xi;
  loop_->post(std::move(e));
}

storage::TumTrajectory Pipeline::corrected_trajectory() const {
  const std::map<std::uint32_t, loop::NodePoses> nodes = loop_->session_nodes();
  storage::TumTrajectory out;
  out.reserve(frames_seen_.size());
  for (const FrameRecord& r : frames_seen_) {
    // Frames before the first keyframe went to the first segment.
    auto it = r.segment ? nodes.find(std::uint32_t(*r.segment)) : nodes.begin();
    if (it == nodes.end()) {
      out.push_back({r.stamp, r.T_mapped});
      continue;
    }
    const loop::NodePoses& n = it->second;
    out.push_back({r.stamp, n.T_world * n.T_odom.inverse() * r.T_odom});
  }
  return out;
}

}  // namespace rmgs::service
