// Keyframe, loopframe and segment selection (PAPER.md, Sec. III-B), fed one front-end frame
// summary at a time. The rules:
//
//  - Training keyframe: a non-held-out frame with an image whose frame id is at least
//    `keyframe_gap` past the last training keyframe's (the first such frame is one). The gap
//    is measured in frame ids, so a frame that would have been picked but has no image or is
//    held out moves the keyframe to the next eligible frame instead of skipping a period.
//  - Evaluation keyframe: EVERY held-out frame with an image, regardless of the gap (the
//    data set decides which views are held out; dropping some would shrink the evaluation
//    set). It does not move the gap counter, is never a loopframe and is never trained on.
//  - Loopframe: the first training keyframe, and then each training keyframe whose motion
//    relative to the last loopframe (T_lf⁻¹ T) exceeds (strictly) loopframe_translation_m in
//    translation OR loopframe_rotation_deg in rotation angle. Motion is that of the IMU body.
//  - Segments: a loopframe closes the open segment and opens a new one whose first keyframe
//    it is. So the closing loopframe belongs to the NEW segment and the closed one only
//    records it (closed_by); the segments partition the training keyframes. Evaluation
//    keyframes are listed in the segment open when they arrive (those before the first
//    training keyframe go to segment 0, the one that opens next).
//  - finish() closes the open segment, with no closing loopframe.
//
// Ids: keyframes are numbered 0, 1, 2, ... over training and evaluation keyframes together,
// segments 0, 1, 2, ... in the order they open.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "core/time.hpp"
#include "map/segment.hpp"

namespace rmgs::mapping {

struct KeyframePolicyConfig {
  // Chosen (the paper gives no value): 5 frames = 2 keyframes/s at the 10 Hz FAST-LIVO2
  // camera, about 0.5 m apart at walking speed, enough overlap for training views.
  int keyframe_gap = 5;
  // Chosen: the feed-forward model pairs consecutive loopframe images, which must still
  // overlap, so loopframes stay about 1 m or 15 degrees apart.
  double loopframe_translation_m = 1.0;
  double loopframe_rotation_deg = 15.0;

  // Throws std::invalid_argument when a value is out of the ranges parse accepts.
  void check() const;
};

// Reads keys keyframe_gap [1, 1000], loopframe_translation_m [0.01, 1000] and
// loopframe_rotation_deg [0.1, 180] from `section`; absent keys keep the defaults. An
// unknown key or out-of-range value is a core::ConfigError naming it.
KeyframePolicyConfig parse_keyframe_policy_config(const core::ConfigNode& section);

// What the policy needs of a front-end frame (mapping does not include the front-end).
struct FrameSummary {
  std::uint64_t frame_id = 0;  // strictly increasing along a stream
  core::TimeNs stamp = 0;      // non-decreasing along a stream
  core::SE3 T_world_imu;
  bool held_out = false;
  bool has_image = false;
};

struct KeyframeDecision {
  bool keyframe = false;   // a keyframe (training or evaluation); the rest is unset otherwise
  bool held_out = false;   // an evaluation keyframe
  bool loopframe = false;  // opened a new segment
  std::uint64_t keyframe_id = 0;
  std::uint64_t segment_id = 0;  // the segment the keyframe belongs to
  // The segment this loopframe closed (closed_by = keyframe_id), if one was open.
  std::optional<map::Segment> closed;
};

class KeyframePolicy {
 public:
  // Throws std::invalid_argument for an invalid config.
  explicit KeyframePolicy(const KeyframePolicyConfig& config);

  // Decides about the next frame. Throws std::invalid_argument when frame ids do not
  // increase or stamps go back, std::logic_error after finish().
  KeyframeDecision add(const FrameSummary& frame);

  // Closes and returns the open segment (closed_by unset); nullopt when none is open (no
  // training keyframe yet, or finish() already called). Afterwards add() throws.
  std::optional<map::Segment> finish();

  // Numbers the next keyframe and segment from these ids (a session that extends a stored
  // map continues its numbering). Only before the first add(), else std::logic_error.
  void continue_ids(std::uint64_t next_keyframe_id, std::uint64_t next_segment_id);

  // The world frame moved (a loop correction, world ← world): the poses it compares new
  // frames with move too, so the jump is not taken for motion.
  void move_world(const core::SE3& T);

  // Shedding mapping work under load (issue 19, service/mapping_shedding.hpp): the gap
  // between training keyframes becomes `scale` × keyframe_gap (scale >= 1; 1 restores it)
  // from the next frame on. Held-out keyframes are never shed, and a loopframe is only
  // delayed to the next keyframe, so segments still close. std::invalid_argument for < 1.
  void set_gap_scale(int scale);
  // Training keyframes the configured gap would have made but the scaled gap did not:
  // one per keyframe_gap frames passed beyond it.
  std::uint64_t keyframes_shed() const { return shed_; }

  // The segment being filled, if any.
  const std::optional<map::Segment>& open_segment() const { return open_; }
  const KeyframePolicyConfig& config() const { return config_; }

 private:
  bool exceeds_loopframe_motion(const core::SE3& T_world_imu) const;

  KeyframePolicyConfig config_;
  bool finished_ = false;
  std::optional<FrameSummary> last_frame_;
  std::optional<std::uint64_t> last_training_frame_id_;
  std::uint64_t gap_scale_ = 1, shed_ = 0;
  std::uint64_t last_shed_mark_ = 0;  // frame id of the last keyframe made or shed
  core::SE3 T_world_last_loopframe_;
  std::uint64_t next_keyframe_id_ = 0;
  std::uint64_t next_segment_id_ = 0;
  std::optional<map::Segment> open_;
  std::vector<std::uint64_t> held_out_before_first_segment_;
};

}  // namespace rmgs::mapping
