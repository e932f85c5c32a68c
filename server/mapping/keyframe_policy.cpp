#include "mapping/keyframe_policy.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace rmgs::mapping {

namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

void KeyframePolicyConfig::check() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("KeyframePolicyConfig: " + what);
  };
  if (keyframe_gap < 1 || keyframe_gap > 1000) fail("keyframe_gap must be in [1, 1000]");
  if (!(loopframe_translation_m >= 0.01 && loopframe_translation_m <= 1000))
    fail("loopframe_translation_m must be in [0.01, 1000]");
  if (!(loopframe_rotation_deg >= 0.1 && loopframe_rotation_deg <= 180))
    fail("loopframe_rotation_deg must be in [0.1, 180]");
}

KeyframePolicyConfig parse_keyframe_policy_config(const core::ConfigNode& s) {
  KeyframePolicyConfig c;
  c.keyframe_gap = s.get_in_range<int>("keyframe_gap", c.keyframe_gap, 1, 1000);
  c.loopframe_translation_m =
      s.get_in_range<double>("loopframe_translation_m", c.loopframe_translation_m, 0.01, 1000.0);
  c.loopframe_rotation_deg =
      s.get_in_range<double>("loopframe_rotation_deg", c.loopframe_rotation_deg, 0.1, 180.0);
  s.check_no_unknown_keys();
  return c;
}

KeyframePolicy::KeyframePolicy(const KeyframePolicyConfig& config) : config_(config) {
  config_.check();
}

bool KeyframePolicy::exceeds_loopframe_motion(const core::SE3& T_world_imu) const {
  const core::SE3 rel = T_world_last_loopframe_.inverse() * T_world_imu;
  const double angle_deg = rel.rotation().log().norm() * 180.0 / kPi;
  return rel.translation().norm() > config_.loopframe_translation_m ||
         angle_deg > config_.loopframe_rotation_deg;
}

void KeyframePolicy::continue_ids(std::uint64_t next_keyframe_id, std::uint64_t next_segment_id) {
  if (last_frame_ || finished_)
    throw std::logic_error("KeyframePolicy::continue_ids after the first frame");
  next_keyframe_id_ = next_keyframe_id;
  next_segment_id_ = next_segment_id;
}

void KeyframePolicy::move_world(const core::SE3& T) {
  T_world_last_loopframe_ = T * T_world_last_loopframe_;
  if (last_frame_) last_frame_->T_world_imu = T * last_frame_->T_world_imu;
}

void KeyframePolicy::set_gap_scale(int scale) {
  if (scale < 1)
    throw std::invalid_argument("KeyframePolicy::set_gap_scale: scale must be at least 1, got " +
                                std::to_string(scale));
  gap_scale_ = static_cast<std::uint64_t>(scale);
}

KeyframeDecision KeyframePolicy::add(const FrameSummary& f) {
  if (finished_) throw std::logic_error("KeyframePolicy::add after finish()");
  if (last_frame_) {
    if (f.frame_id <= last_frame_->frame_id)
      throw std::invalid_argument("KeyframePolicy: frame id " + std::to_string(f.frame_id) +
                                  " does not follow " + std::to_string(last_frame_->frame_id));
    if (f.stamp < last_frame_->stamp)
      throw std::invalid_argument("KeyframePolicy: frame " + std::to_string(f.frame_id) +
                                  " goes back in time");
  }
  last_frame_ = f;

  KeyframeDecision d;
  if (!f.has_image) return d;  // a keyframe is a view: without an image there is nothing to keep

  if (f.held_out) {
    d.keyframe = true;
    d.held_out = true;
    d.keyframe_id = next_keyframe_id_++;
    if (open_) {
      d.segment_id = open_->id;
      open_->held_out_keyframe_ids.push_back(d.keyframe_id);
    } else {
      d.segment_id = next_segment_id_;
      held_out_before_first_segment_.push_back(d.keyframe_id);
    }
    return d;
  }

  const auto gap = static_cast<std::uint64_t>(config_.keyframe_gap);
  if (last_training_frame_id_) {
    const std::uint64_t since = f.frame_id - *last_training_frame_id_;
    if (since < gap * gap_scale_) {
      if (since >= gap && f.frame_id - last_shed_mark_ >= gap) {
        ++shed_;  // the configured gap would have made this one a keyframe
        last_shed_mark_ = f.frame_id;
      }
      return d;
    }
  }
  last_training_frame_id_ = f.frame_id;
  last_shed_mark_ = f.frame_id;

  d.keyframe = true;
  d.keyframe_id = next_keyframe_id_++;
  d.loopframe = !open_ || exceeds_loopframe_motion(f.T_world_imu);
  if (d.loopframe) {
    if (open_) {
      open_->closed_by = d.keyframe_id;
      d.closed = std::move(open_);
    }
    map::Segment s;
    s.id = next_segment_id_++;
    s.opened_by = d.keyframe_id;
    s.held_out_keyframe_ids = std::move(held_out_before_first_segment_);
    held_out_before_first_segment_.clear();
    open_ = std::move(s);
    T_world_last_loopframe_ = f.T_world_imu;
  }
  open_->keyframe_ids.push_back(d.keyframe_id);
  d.segment_id = open_->id;
  return d;
}

std::optional<map::Segment> KeyframePolicy::finish() {
  finished_ = true;
  std::optional<map::Segment> out = std::move(open_);
  open_.reset();
  return out;
}

}  // namespace rmgs::mapping
