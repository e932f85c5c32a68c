// The map actor (DESIGN.md §2): the one writer of the Gaussian map. It owns a
// render::Backend and optimizes it continuously in its own thread; other threads send it
// commands (insert a segment, apply a correction, request a snapshot) that it applies
// between optimization iterations, in the order they were sent. Readers get copies.
//
// Each iteration: views drawn by a WindowSampler over the committed, non-held-out
// keyframes; only the `trainable_segments` most recent segments (highest ids) are
// trainable, older ones are frozen in the backend; one backend train_step; every
// `prune_every` iterations, Gaussians with sigmoid(opacity) < prune_opacity are removed,
// at most floor(max_prune_ratio * size) per pass (the lowest opacities first).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "core/thread_priority.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"
#include "mapping/window_sampler.hpp"
#include "render/backend.hpp"

namespace rmgs::mapping {

struct MapActorConfig {
  // K: chosen equal to the sampler's default recent window (the paper gives no value).
  int trainable_segments = 2;
  WindowSamplerConfig views;  // recent/history view counts per iteration
  // 3DGS densification_interval: its opacity pruning runs every 100 iterations.
  int prune_every = 100;
  // 3DGS min_opacity for pruning.
  double prune_opacity = 0.005;
  // Ours: a pass removes at most 10 % of the map, so a bad stretch of training cannot
  // wipe out a segment at once.
  double max_prune_ratio = 0.1;
  std::uint64_t seed = 0;  // view sampling; same seed + same commands = same views

  // Throws std::invalid_argument when a value is out of the ranges parse accepts.
  void check() const;
};

// Reads trainable_segments [1, 1000], prune_every [1, 1e6], prune_opacity [0, 1],
// max_prune_ratio [0, 1], seed, and an optional `views` child (parse_window_sampler_config)
// from `section`. An unknown key or out-of-range value is a core::ConfigError naming it.
MapActorConfig parse_map_actor_config(const core::ConfigNode& section);

// Pinhole intrinsics of a segment's keyframe images (undistorted, pixels). Keyframes carry
// no intrinsics, so the inserter passes them with the segment; all keyframes of one
// insert share them.
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// End-of-stream refinement budget: runs until either limit is reached (0 = no limit on
// that one; at least one must be set).
struct RefineBudget {
  std::uint64_t iterations = 0;
  double seconds = 0;
  // The stream has ended, so nothing new arrives that the K-newest rule protects: by
  // default every segment becomes trainable for the refinement (and stays so).
  bool all_trainable = true;
  // And the recent/history windows, which favour the newest segments while the map grows,
  // give way to a uniform draw of the same number of views over every keyframe.
  bool uniform_views = true;
};

struct RefineReport {
  std::uint64_t iterations = 0;
  double first_loss = 0, last_loss = 0;  // 0 when no iteration ran
  double seconds = 0;
};

struct MapActorStats {
  // Live part (the actor's thread).
  std::uint64_t iterations = 0;
  double first_loss = 0, last_loss = 0;  // loss of the first / latest live iteration
  // Refinement part (refine() calls), reported apart.
  std::uint64_t refine_iterations = 0;
  double refine_last_loss = 0;
  // Map.
  std::size_t gaussians = 0;
  std::size_t segments = 0;
  std::size_t keyframes = 0;  // trainable
  std::size_t held_out = 0;   // kept for evaluation, never trained on
  std::size_t pruned = 0;     // total removed by pruning
  // Live iteration slots given up to tracking (set_idle_slots): the optimizer idled for
  // that many iterations' time.
  std::uint64_t iterations_shed = 0;
  std::string error;  // non-empty when the actor thread stopped on an exception
};

class MapActor {
 public:
  // Takes ownership of `backend` (which must be empty or hold only Gaussians of segments
  // the actor will never be told about). Throws std::invalid_argument on a bad config or a
  // null backend. Nothing runs until start() or refine().
  MapActor(std::unique_ptr<render::Backend> backend, const MapActorConfig& config);
  // stop(), then destroys the backend. Futures of snapshots never applied get
  // std::future_error (broken_promise).
  ~MapActor();
  MapActor(const MapActor&) = delete;
  MapActor& operator=(const MapActor&) = delete;

  // start(), stop(), running() and refine() belong to one controlling thread (the owner);
  // the commands and the readers below may be called from any thread.
  // Starts the optimizer thread; no-op while it runs. May be called again after stop().
  // `entry` (may be empty) runs the optimizer's loop on the new thread (e.g. after lowering
  // its priority, inside a task arena of its own; core/thread_priority.hpp).
  void start(core::ThreadEntry entry = {});
  // Asks the thread to finish its current iteration and joins it. Idempotent; safe when
  // never started. Commands still queued stay queued (a later start()/refine() applies them).
  void stop();
  bool running() const { return thread_.joinable(); }

  // Load shedding (issue 19), any thread: after each live iteration of duration d the
  // thread idles `slots` × d (commands and stop() still wake it), so it runs 1/(slots+1)
  // of the time and each iteration counts `slots` in stats().iterations_shed. 0 (the
  // default) idles never; refine() ignores it. std::invalid_argument below 0.
  void set_idle_slots(int slots);

  // Commands: callable from any thread, applied by the actor between iterations in order.
  // Inserts `gaussians` tagged `segment_id` and the keyframes as training views (held-out
  // ones are kept apart and never trained on); every keyframe's segment_id is set to
  // `segment_id`. Throws std::invalid_argument (on the caller's thread, nothing queued) for
  // inconsistent Gaussians or keyframes, non-positive focal lengths, or a segment id
  // already inserted.
  void insert_segment(map::Gaussians gaussians, std::uint32_t segment_id,
                      std::vector<map::Keyframe> keyframes, const CameraIntrinsics& intrinsics);
  // Moves the segment's Gaussians rigidly by T (world ← world) and its keyframes' poses
  // (T_world_camera ← T T_world_camera, same for T_world_imu). Unknown segment: no-op.
  void apply_correction(std::uint32_t segment_id, const core::SE3& T);
  // Removes the segment's Gaussians closer than radius_m to a Gaussian of another segment:
  // after a segment was inserted in a wrong place (a session not yet aligned to the stored
  // map it extends) and then moved into the right one, it duplicates what was there.
  void deduplicate_segment(std::uint32_t segment_id, double radius_m);
  // A copy of the map as it is after every command sent before this one is applied.
  // If the actor thread died on an exception (stats().error), the future holds a
  // std::runtime_error instead of blocking.
  std::future<map::Gaussians> request_snapshot();
  // The same, with the segment id of each Gaussian (for loop closure's source and target
  // sets); the copy is taken between two iterations, so the optimizer barely pauses.
  struct SegmentedSnapshot {
    map::Gaussians gaussians;
    std::vector<std::uint32_t> segment_ids;  // one per Gaussian
  };
  std::future<SegmentedSnapshot> request_segmented_snapshot();

  // Consistent copy, any thread.
  MapActorStats stats() const;
  // How often each keyframe id has been a training view so far, any thread.
  std::map<std::uint64_t, std::uint64_t> trained_view_counts() const;
  // Current T_world_camera of an inserted keyframe (training or held-out), any thread.
  std::optional<core::SE3> keyframe_pose(std::uint64_t keyframe_id) const;
  // Current T_world_camera of every inserted keyframe, by keyframe id, any thread (the
  // viewer's trajectory: corrections applied).
  std::map<std::uint64_t, core::SE3> keyframe_poses() const;

  // Synchronous, on the caller's thread, only while the thread is not running (else
  // std::logic_error): applies queued commands, then runs iterations within `budget`
  // (std::invalid_argument when it sets no limit). Stops early when there is nothing to
  // train. Counted in stats' refine part, not the live part.
  RefineReport refine(const RefineBudget& budget);

  // Synchronous, only while the thread is not running (else std::logic_error); both apply
  // queued commands first. The map as it is now:
  map::Gaussians snapshot_now();
  // The segment id of each Gaussian of snapshot_now(), in the same order.
  std::vector<std::uint32_t> segment_ids_now();
  // Every held-out keyframe rendered at its current pose (corrections applied), in insertion
  // order, with the keyframe (its recorded image is the reference).
  struct HeldOutRender {
    map::Keyframe keyframe;
    render::RenderImages images;
  };
  std::vector<HeldOutRender> render_held_out();

 private:
  struct Insert {
    map::Gaussians gaussians;
    std::uint32_t segment = 0;
    std::vector<map::Keyframe> keyframes;
    CameraIntrinsics intrinsics;
  };
  struct Correction {
    std::uint32_t segment = 0;
    core::SE3 T;
  };
  struct Deduplicate {
    std::uint32_t segment = 0;
    double radius_m = 0;
  };
  struct Snapshot {
    std::promise<map::Gaussians> promise;
    std::shared_ptr<std::promise<SegmentedSnapshot>> segmented;  // set: that one instead
  };
  using Command = std::variant<Insert, Correction, Snapshot, Deduplicate>;

  // A committed keyframe and its training view (images converted once, camera kept in
  // step with the pose).
  struct View {
    map::Keyframe keyframe;
    render::TrainingView view;
  };

  void enqueue(Command c);
  void run();            // thread body
  void apply_pending();  // actor thread (or refine's caller)
  void apply(Insert& c);
  void apply(Correction& c);
  void apply(Snapshot& c);
  void apply(Deduplicate& c);
  void update_frozen();
  // One iteration; false (nothing done) when no view can be drawn. Sets *loss. `uniform`:
  // views drawn uniformly over all keyframes instead of by window.
  bool iterate(double* loss, bool uniform = false);
  void prune();
  void idle_after(double iteration_s);  // actor thread: set_idle_slots' wait
  void publish_map_stats();             // caller holds stats_mutex_

  std::unique_ptr<render::Backend> backend_;
  const MapActorConfig config_;
  WindowSampler sampler_;

  // Owned by whoever runs the optimization (thread or refine caller), never both at once.
  std::vector<View> views_;  // trainable keyframes
  std::vector<View> held_out_;
  std::set<std::uint32_t> segments_;  // committed
  std::set<std::uint32_t> frozen_;
  bool all_trainable_ = false;          // set by a refine() with all_trainable
  std::uint64_t total_iterations_ = 0;  // live + refine, drives the prune period

  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::vector<Command> queue_;
  std::set<std::uint32_t> accepted_segments_;  // ids ever queued, to reject duplicates
  std::exception_ptr failed_;                  // set when the thread died on an exception
  std::atomic<bool> stop_requested_{false};
  std::atomic<int> idle_slots_{0};
  std::thread thread_;

  mutable std::mutex stats_mutex_;
  MapActorStats stats_;
  std::map<std::uint64_t, std::uint64_t> view_counts_;
  std::map<std::uint64_t, core::SE3> poses_;
};

}  // namespace rmgs::mapping
