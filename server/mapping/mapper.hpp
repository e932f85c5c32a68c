// The mapper (DESIGN.md §1): front-end frames in, finished segments out. Per frame it runs
// the keyframe policy, keeps keyframe images (at the training resolution) and aggregates the
// frame's coloured world points into the open segment; when a loopframe closes a segment it
// computes the voxel-PCA priors of the segment's points, runs the feed-forward model on the
// segment's two loopframe views (when one is configured), initializes one Gaussian per point
// by the cascade, drops those too close to Gaussians it already sent (ProximityIndex), and
// hands the rest with the segment's keyframes to a sink (the MapActor's insert_segment).
//
// Rules this implementation fixes:
// - A frame's points go to the segment open when the frame arrives; a loopframe's own
//   points go to the segment it opens. Points of frames before the first keyframe go to
//   segment 0.
// - Held-out frames' points keep their geometry but lose their colour (it came from an
//   evaluation image, which must not reach the map); with drop_uncolored (default) they,
//   and every point no camera saw, are not initialized at all: such Gaussians would have no
//   colour and, mostly, no training view.
// - The cascade's views: previous = the segment's opening loopframe, current = the
//   loopframe that closed it, or (stream end) the segment's last training keyframe.
//   The model runs twice per segment, once per view (the other image as its pair).
// - Keyframe images are resized to train_scale (area filter; depth: the nearest return in
//   each source block) and the intrinsics scaled with pixel centres at integers, so training
//   and the cascade's per-pixel rules work at that resolution.
// - Training keyframes add sky-shell Gaussians (sky_shell.hpp) to their segment.
// - De-duplication is against everything this mapper sent before (its own index); Gaussians
//   the optimizer pruned or moved since are not looked up (cheap, and conservative).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "core/time.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"
#include "map/world_point.hpp"
#include "mapping/cascaded_init.hpp"
#include "mapping/ffm/ffm_runner.hpp"
#include "mapping/insertion.hpp"
#include "mapping/keyframe_policy.hpp"
#include "mapping/map_actor.hpp"
#include "mapping/sky_shell.hpp"
#include "mapping/voxel_pca.hpp"

namespace rmgs::mapping {

// What the mapper needs of one front-end frame (mapping does not include the front-end;
// the caller converts its frames).
struct MapperFrame {
  std::uint64_t frame_id = 0;  // strictly increasing
  core::TimeNs stamp = 0;      // non-decreasing
  core::SE3 T_world_imu;
  std::vector<map::WorldPoint> points;  // W
  // Undistorted RGB8 (3 per pixel) and depth (camera z, m, 0 = none), the rig camera's full
  // size; empty when the frame has no image.
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::vector<float> depth;
  bool held_out = false;
  // The camera in I for this image (the front-end's online calibration); nullopt: the rig's
  // MapperCamera::T_imu_camera.
  std::optional<core::SE3> T_imu_camera;
  bool has_image() const { return !rgb.empty(); }
};

// The rig camera at its full (undistorted) resolution.
struct MapperCamera {
  int width = 0, height = 0;
  CameraIntrinsics intrinsics;
  core::SE3 T_imu_camera;
};

struct MapperConfig {
  KeyframePolicyConfig keyframes;
  VoxelPcaConfig pca;
  CascadedInitConfig init;
  InsertionConfig insertion;
  SkyShellConfig sky;
  InitVariant variant = InitVariant::kFull;
  // Chosen: 0.5 = the 640×512 FAST-LIVO2 image at 320×256, a quarter of the pixels, so
  // the CPU backend trains several views per second; 1 keeps the full resolution.
  double train_scale = 0.5;
  bool drop_uncolored = true;  // see the rules above

  void check() const;  // std::invalid_argument naming the bad value
};

// Reads train_scale (0.05, 1], drop_uncolored, init_variant (full|no_ffm|no_pca|points) and
// the children keyframes, voxel_pca, init, insertion, sky (each optional) of a `mapping` section,
// each range-checked (core::ConfigError naming the key). The section's other children
// (actor, ffm) belong to their own parsers, so the caller runs check_no_unknown_keys() on
// the section once all are read.
MapperConfig parse_mapper_config(const core::ConfigNode& section);

// The training resolution of a camera: size round(s * w) × round(s * h) (at least 1) and
// intrinsics scaled per axis with pixel centres at integers (c' = (c + 0.5) s' − 0.5).
MapperCamera scaled_camera(const MapperCamera& full, double scale);

struct SegmentReport {
  std::uint64_t segment_id = 0;
  core::TimeNs opened_at = 0;                // stamp of the opening loopframe
  core::Vec3 position = core::Vec3::Zero();  // opening loopframe's IMU position, W
  std::size_t keyframes = 0, held_out = 0;
  std::size_t points = 0;      // aggregated (after dropping uncoloured ones)
  std::size_t candidates = 0;  // Gaussians initialized
  std::size_t inserted = 0;    // novel ones sent to the sink (LiDAR points)
  std::size_t sky = 0;         // sky-shell Gaussians sent with them (sky_shell.hpp)
  std::size_t model = 0, pca = 0, heuristic = 0;  // sources of the candidates
  double beta = 1.0;
  double init_ms = 0;  // PCA + model + cascade + de-duplication
};

struct MapperStats {
  std::uint64_t frames = 0;
  std::uint64_t keyframes = 0, held_out_keyframes = 0, loopframes = 0;
  std::uint64_t segments = 0;        // sent to the sink
  std::uint64_t keyframes_shed = 0;  // under load (set_keyframe_gap_scale)
  std::uint64_t points = 0, uncolored_dropped = 0;
  std::uint64_t candidates = 0, inserted = 0, duplicates = 0, sky = 0;
  std::uint64_t model = 0, pca = 0, heuristic = 0;
  double init_ms = 0;
};

class Mapper {
 public:
  using SegmentSink =
      std::function<void(map::Gaussians gaussians, std::uint32_t segment_id,
                         std::vector<map::Keyframe> keyframes, const CameraIntrinsics& intrinsics)>;

  // `ffm` may be null (no model: the model branch never applies); not owned, must outlive
  // the mapper. Throws std::invalid_argument for a bad config or camera, or a null sink.
  Mapper(const MapperConfig& config, const MapperCamera& camera, const FfmRunner* ffm,
         SegmentSink sink);

  // Processes one frame, in stream order; may call the sink once (a segment closed). Throws
  // std::invalid_argument for an image whose size differs from the camera's, or frame ids /
  // stamps out of order; exceptions from the sink propagate.
  void add(MapperFrame frame);
  // Closes the open segment and sends it. Afterwards add() throws std::logic_error.
  void finish();

  // Continues a stored map (a session extending it): keyframe and segment ids start at the
  // given ones, and `existing` (the stored Gaussians, world frame) joins the de-duplication
  // indices, so new segments add only what the stored map lacks (its sky shell included).
  // Only before the first add(), else std::logic_error; std::invalid_argument for a
  // non-finite mean.
  void continue_map(const map::Gaussians& existing, std::uint64_t next_keyframe_id,
                    std::uint64_t next_segment_id);

  // A loop correction moved the world (world ← world): what the mapper holds for segments
  // not yet sent (the open segment's points, keyframes and sky, points and held-out
  // keyframes before the first keyframe) and the keyframe policy's poses move by T, so the
  // segment lands in the corrected frame as its later frames do.
  void move_world(const core::SE3& T);
  // Fewer keyframes while the machine cannot keep up (KeyframePolicy::set_gap_scale).
  void set_keyframe_gap_scale(int scale) { policy_.set_gap_scale(scale); }

  // The segment a frame added now would go to (nullopt before the first keyframe: segment
  // of the first loopframe then).
  std::optional<std::uint64_t> open_segment_id() const {
    return open_ ? std::optional<std::uint64_t>(open_->id) : std::nullopt;
  }

  // The segment the sink is being called with, as initialized BEFORE de-duplication (what
  // the segment's frames saw, also where the map already had Gaussians): loop closure
  // registers this, since on a revisit de-duplication leaves little of a segment. Valid
  // inside the sink call (and until the next segment closes).
  const map::Gaussians& last_candidates() const { return last_candidates_; }

  const MapperStats& stats() const { return stats_; }
  const std::vector<SegmentReport>& segment_reports() const { return reports_; }
  // Every held-out keyframe so far (images at the training resolution), for evaluation.
  const std::vector<map::Keyframe>& held_out_keyframes() const { return held_out_; }
  // The camera at the training resolution (what the keyframes and the sink use).
  const MapperCamera& training_camera() const { return camera_; }
  bool finished() const { return finished_; }

 private:
  struct OpenSegment {
    std::uint64_t id = 0;
    std::vector<map::Keyframe> keyframes;  // training ones first come first, then held-out
    std::vector<map::WorldPoint> points;
    map::Gaussians sky;
  };
  map::Keyframe make_keyframe(const MapperFrame& f, const KeyframeDecision& d) const;
  void close(OpenSegment seg, const map::Keyframe* closing);
  render::Camera camera_at(const map::Keyframe& k) const;

  MapperConfig config_;
  MapperCamera full_camera_, camera_;
  const FfmRunner* ffm_;
  SegmentSink sink_;
  KeyframePolicy policy_;
  ProximityIndex index_;
  ProximityIndex far_index_;  // the same means at far_radius_m (insertion.hpp)
  ProximityIndex sky_index_;  // the sky shell's directions (radius = its spacing)
  std::optional<OpenSegment> open_;
  std::vector<map::WorldPoint> before_first_;  // points before the first keyframe
  std::vector<map::Keyframe> held_out_before_first_;
  std::vector<map::Keyframe> held_out_;
  std::vector<SegmentReport> reports_;
  map::Gaussians last_candidates_;
  MapperStats stats_;
  bool finished_ = false;
};

}  // namespace rmgs::mapping
