// loop::LoopCloser (DESIGN.md §1-2, PAPER.md Sec. III-D): closes loops on the Gaussian map
// on its own thread. Every segment the mapper closes arrives as a LoopframeEvent (its
// opening loopframe = one pose-graph node); the closer
//   1. adds the node and the odometry edge from the previous one (the front-end's relative
//      pose, weighted by its covariance);
//   2. looks for historical loopframes near it (LoopCandidates) and, nearest first, builds
//      the source set (the new segment's Gaussians near its keyframes) and the target set
//      (the map's Gaussians in the frusta of the candidate's keyframes, within d_max,
//      without the source) from one map snapshot, taken between two optimizer iterations;
//   3. registers them with Gaussian-GICP (a coarse and a fine pass) and accepts the loop
//      only when it converged, overlaps, fits, and moves the segment by no more than the
//      odometry can have drifted since the candidate;
//   4. adds the loop edge (robust loss), re-solves the pose graph, and moves every segment
//      whose node moved, with its keyframes, by that node's rigid correction, through the
//      map access (MapActor commands); the correction of the newest node becomes the world
//      correction for frames still to come.
// Loopframes of a stored map (a session extending it) are candidates from the start; they
// stay fixed. The first loop accepted against one aligns the whole session to the stored
// map (every session segment moves by that registration), reported in the stats.
//
// Frames: poses are T_world_imu / T_world_camera in the map's world frame W; corrections
// are world←world rigid transforms. Not copyable; post() from any thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/se3.hpp"
#include "core/thread_priority.hpp"
#include "core/time.hpp"
#include "loop/loop_candidates.hpp"
#include "loop/loop_closure_config.hpp"
#include "loop/pose_graph.hpp"
#include "loop/target_set.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"

namespace rmgs::loop {

// One closed segment, seen from loop closure.
struct LoopframeEvent {
  std::uint32_t segment_id = 0;
  std::uint64_t loopframe_id = 0;  // the keyframe id of its opening loopframe (the node)
  core::TimeNs stamp = 0;
  core::SE3 T_world_imu;  // the loopframe as mapped (world correction applied)
  // The front-end's own estimate (no correction): odometry edges come from these.
  core::SE3 T_odom_imu;
  core::Mat6 odometry_covariance = core::Mat6::Identity() * 1e-4;  // ξ = [ρ; φ], m², rad²
  // The segment's training keyframes (images not needed: poses and sizes).
  std::vector<map::Keyframe> keyframes;
  // The registration source: the segment's Gaussians as initialized, before the mapper's
  // de-duplication (on a revisit that leaves little of it), in the same world frame as
  // T_world_imu. Empty: the segment's Gaussians in the map snapshot are used instead.
  map::Gaussians source;
  PinholeIntrinsics intrinsics;
  // The product of the world corrections (MapAccess::correct_world) the mapper had applied
  // when it mapped this segment. The closer runs behind the mapper: a segment mapped before
  // a correction reached it is moved by the rest (issued · applied⁻¹) when it is handled.
  core::SE3 world_applied;
};

// One registration the closer ran, with its inputs as they were before the voxel
// thinning: what a benchmark needs to run it again with other settings
// (rmgs-bench-loop-register). Gaussians in the map's world frame.
struct LoopTrial {
  std::uint64_t from = 0, to = 0;  // candidate node, current node
  core::TimeNs from_stamp = 0, to_stamp = 0;
  core::SE3 T_world_from, T_world_to;  // the two nodes' IMU poses when it ran
  bool to_stored_map = false;          // the candidate is from a stored map
  bool coarse_first = false;           // a session not yet aligned: the coarse pass ran first
  double path_m = 0;                   // odometry path between the two (the drift gate's)
  map::Gaussians source, target;       // degree-0 copies (shape and opacity, no colour)
};

// What the closer may do to the map (the service wires these to the MapActor and mapper).
struct MapAccess {
  struct Snapshot {
    map::Gaussians gaussians;
    std::vector<std::uint32_t> segment_ids;  // one per Gaussian
  };
  // A copy of the map with every segment posted so far (blocks until the optimizer hands it).
  std::function<Snapshot()> snapshot;
  // Moves a segment's Gaussians and keyframes by T (world ← world).
  std::function<void(std::uint32_t segment, const core::SE3& T)> correct_segment;
  // Frames not yet mapped: W ← T · W (and the mapper's open segment moves by T).
  std::function<void(const core::SE3& T)> correct_world;
  // Optional: drops a segment's Gaussians that duplicate other segments' (after a session
  // inserted before its alignment to a stored map was moved into place).
  std::function<void(std::uint32_t segment)> deduplicate_segment;
  // Optional: called on the closer's thread with every registration before it runs.
  std::function<void(const LoopTrial&)> observe_trial;
};

struct LoopClosure {
  std::uint64_t from = 0, to = 0;  // candidate node, current node
  core::TimeNs from_stamp = 0, to_stamp = 0;
  core::SE3 T_from_to;         // the loop edge's measurement: to's IMU pose in from's
  bool to_stored_map = false;  // the candidate is from a stored map
  double correction_m = 0, correction_deg = 0;  // how far the loop moved the current segment
  double rmse_m = 0;
  std::size_t inliers = 0, source = 0, target = 0;
  double seconds = 0;  // registration + pose graph
};

struct LoopClosureStats {
  std::uint64_t events = 0;  // segments seen
  std::uint64_t with_candidates = 0;
  std::uint64_t candidates_tried = 0;
  std::uint64_t accepted = 0;
  // Registered and within the gates, but too small a correction to apply (see
  // LoopClosureConfig::min_loop_correction_m).
  std::uint64_t consistent = 0;
  std::map<std::string, std::uint64_t> rejections;  // reason → count
  std::vector<LoopClosure> loops;                   // accepted, in order
  bool aligned_to_stored = false;      // a session extending a stored map was aligned to it
  core::SE3 alignment;                 // that alignment (world ← session world)
  double busy_s = 0, max_event_s = 0;  // time spent on events (total, worst)
  std::uint64_t segments_corrected = 0;
  std::string error;  // non-empty when the thread stopped on an exception
};

struct NodePoses {
  core::SE3 T_world;  // current estimate, W
  core::SE3 T_odom;   // the front-end's, uncorrected
};

class LoopCloser {
 public:
  // Throws std::invalid_argument for a bad config or a missing access function.
  LoopCloser(const LoopClosureConfig& config, MapAccess access);
  ~LoopCloser();  // stop()
  LoopCloser(const LoopCloser&) = delete;
  LoopCloser& operator=(const LoopCloser&) = delete;

  // A loopframe of a stored map (before start()): a candidate, fixed in the graph.
  void add_stored(const LoopframeEvent& e);
  // Starts the closer's thread; `entry` (may be empty) runs the closer's loop on it (e.g.
  // after lowering its priority below tracking's; core/thread_priority.hpp).
  void start(core::ThreadEntry entry = {});
  // Queues a closed segment (any thread; events are handled in order).
  void post(LoopframeEvent e);
  // Blocks until every event posted so far is handled (or the thread failed).
  void drain();
  // Finishes the event in hand and joins; queued events are dropped. Idempotent.
  void stop();

  LoopClosureStats stats() const;  // consistent copy, any thread
  const LoopClosureConfig& config() const { return config_; }
  // The current pose and the odometry pose of each session node, by segment id. Only after
  // stop() (the thread owns them while it runs): std::logic_error otherwise.
  std::map<std::uint32_t, NodePoses> session_nodes() const;

 private:
  struct Node {
    std::uint64_t id = 0;
    std::uint32_t segment = 0;
    std::size_t index = 0;  // order of arrival (stored ones first)
    bool stored = false;
    core::TimeNs stamp = 0;
    core::SE3 T_world;  // current estimate (as the map holds it)
    core::SE3 T_odom;
    double path_m = 0;  // odometry path length from the session's first node
    std::vector<map::Keyframe> keyframes;
    PinholeIntrinsics intrinsics;
  };
  void run();
  void handle(LoopframeEvent e);
  // Tries one candidate; true when the loop was accepted and applied.
  bool try_candidate(const Node& current, const Node& candidate, const map::Gaussians& source,
                     MapAccess::Snapshot& snap);
  LoopTrial trial_of(const Node& cur, const Node& cand, bool coarse_first, map::Gaussians source,
                     map::Gaussians target) const;
  void apply_solution(const PoseGraphSolution& sol);
  void move_session(const core::SE3& C);  // a cross-session alignment: every session node
  void reject(const std::string& why);

  LoopClosureConfig config_;
  MapAccess access_;
  PoseGraph graph_;
  LoopCandidates candidates_;
  std::map<std::uint64_t, Node> nodes_;
  std::vector<std::uint64_t> order_;  // node ids by index
  std::optional<std::uint64_t> last_session_node_;
  bool has_stored_ = false;
  std::optional<std::size_t> last_loop_index_;
  core::SE3 world_issued_;               // product of every correct_world call
  void issue_world(const core::SE3& T);  // index of the node that closed the last loop

  mutable std::mutex mutex_;  // queue_, busy_, stats_
  std::condition_variable cv_;
  std::deque<LoopframeEvent> queue_;
  bool busy_ = false, stopping_ = false;
  std::thread thread_;
  LoopClosureStats stats_;
};

}  // namespace rmgs::loop
