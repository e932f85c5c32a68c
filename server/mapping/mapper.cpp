#include "mapping/mapper.hpp"

#include "map/rigid_transform.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "mapping/training_images.hpp"

namespace rmgs::mapping {

void MapperConfig::check() const {
  if (!(train_scale > 0.05 && train_scale <= 1.0))
    throw std::invalid_argument("MapperConfig: train_scale must be in (0.05, 1]");
  keyframes.check();
  insertion.check();
  sky.check();
}

MapperConfig parse_mapper_config(const core::ConfigNode& s) {
  MapperConfig c;
  c.train_scale = s.get_in_range<double>("train_scale", c.train_scale, 0.05, 1.0);
  if (c.train_scale <= 0.05) s.fail("train_scale", "must be above 0.05");
  c.drop_uncolored = s.get_or<bool>("drop_uncolored", c.drop_uncolored);
  c.variant = parse_init_variant(
      s.get_choice("init_variant", to_string(c.variant), {"full", "no_ffm", "no_pca", "points"}));
  if (auto n = s.optional_child("keyframes")) c.keyframes = parse_keyframe_policy_config(*n);
  if (auto n = s.optional_child("voxel_pca")) c.pca = parse_voxel_pca_config(*n);
  if (auto n = s.optional_child("init")) c.init = parse_cascaded_init_config(*n);
  if (auto n = s.optional_child("insertion")) c.insertion = parse_insertion_config(*n);
  if (auto n = s.optional_child("sky")) c.sky = parse_sky_shell_config(*n);
  return c;
}

MapperCamera scaled_camera(const MapperCamera& full, double scale) {
  MapperCamera c = full;
  c.width = std::max(1, int(std::lround(full.width * scale)));
  c.height = std::max(1, int(std::lround(full.height * scale)));
  const double sx = double(c.width) / full.width, sy = double(c.height) / full.height;
  c.intrinsics.fx = full.intrinsics.fx * sx;
  c.intrinsics.fy = full.intrinsics.fy * sy;
  c.intrinsics.cx = (full.intrinsics.cx + 0.5) * sx - 0.5;
  c.intrinsics.cy = (full.intrinsics.cy + 0.5) * sy - 0.5;
  return c;
}

Mapper::Mapper(const MapperConfig& config, const MapperCamera& camera, const FfmRunner* ffm,
               SegmentSink sink)
    : config_(config),
      full_camera_(camera),
      ffm_(ffm),
      sink_(std::move(sink)),
      policy_(config.keyframes),
      index_(config.insertion.radius_m),
      far_index_(config.insertion.far_radius_m),
      sky_index_(1.0) {
  config_.check();
  if (!sink_) throw std::invalid_argument("Mapper: no segment sink");
  if (camera.width <= 0 || camera.height <= 0 || !(camera.intrinsics.fx > 0) ||
      !(camera.intrinsics.fy > 0))
    throw std::invalid_argument("Mapper: the camera needs a positive size and focal lengths");
  camera_ = scaled_camera(camera, config_.train_scale);
  // Half the spacing: a new keyframe's row of sky next to the shell's edge is not taken
  // for covered (one stride away), so the shell has no seams.
  sky_index_ = ProximityIndex(0.5 * sky_spacing_m(config_.sky, camera_.intrinsics));
}

render::Camera Mapper::camera_at(const map::Keyframe& k) const {
  render::Camera c;
  c.width = camera_.width;
  c.height = camera_.height;
  c.fx = camera_.intrinsics.fx;
  c.fy = camera_.intrinsics.fy;
  c.cx = camera_.intrinsics.cx;
  c.cy = camera_.intrinsics.cy;
  c.T_camera_world = k.T_world_camera.inverse();
  return c;
}

map::Keyframe Mapper::make_keyframe(const MapperFrame& f, const KeyframeDecision& d) const {
  map::Keyframe k;
  k.id = d.keyframe_id;
  k.frame_id = f.frame_id;
  k.stamp = f.stamp;
  k.T_world_imu = f.T_world_imu;
  k.T_world_camera = f.T_world_imu * f.T_imu_camera.value_or(camera_.T_imu_camera);
  k.width = camera_.width;
  k.height = camera_.height;
  k.rgb = resize_rgb8(f.rgb, f.width, f.height, k.width, k.height);
  if (!f.depth.empty())
    k.depth = resize_depth_nearest(f.depth, f.width, f.height, k.width, k.height);
  k.held_out = d.held_out;
  k.is_loopframe = d.loopframe;
  k.segment_id = d.segment_id;
  return k;
}

void Mapper::add(MapperFrame f) {
  if (finished_) throw std::logic_error("Mapper::add after finish()");
  if (f.has_image()) {
    if (f.width != full_camera_.width || f.height != full_camera_.height)
      throw std::invalid_argument("Mapper: frame " + std::to_string(f.frame_id) + " image is " +
                                  std::to_string(f.width) + "x" + std::to_string(f.height) +
                                  ", the camera is " + std::to_string(full_camera_.width) + "x" +
                                  std::to_string(full_camera_.height));
    if (f.rgb.size() != std::size_t(f.width) * f.height * 3)
      throw std::invalid_argument("Mapper: frame " + std::to_string(f.frame_id) +
                                  " rgb buffer does not match its size");
  }
  FrameSummary s;
  s.frame_id = f.frame_id;
  s.stamp = f.stamp;
  s.T_world_imu = f.T_world_imu;
  s.held_out = f.held_out;
  s.has_image = f.has_image();
  KeyframeDecision d = policy_.add(s);  // validates the order
  ++stats_.frames;
  stats_.keyframes_shed = policy_.keyframes_shed();

  std::optional<map::Keyframe> kf;
  if (d.keyframe) {
    kf = make_keyframe(f, d);
    ++stats_.keyframes;
    if (d.held_out) ++stats_.held_out_keyframes;
    if (d.loopframe) ++stats_.loopframes;
  }
  if (d.closed) {
    if (!open_ || open_->id != d.closed->id)
      throw std::logic_error("Mapper: the policy closed a segment the mapper does not hold");
    OpenSegment seg = std::move(*open_);
    open_.reset();
    close(std::move(seg), &*kf);
  }
  if (d.loopframe) {  // opens a segment (the first one takes what came before)
    open_.emplace();
    open_->id = d.segment_id;
    open_->points = std::move(before_first_);
    open_->sky = map::Gaussians(config_.init.sh_degree);
    open_->keyframes = std::move(held_out_before_first_);
    before_first_.clear();
    held_out_before_first_.clear();
  }

  // Points: held-out frames' colours come from an evaluation image, so they are dropped.
  std::vector<map::WorldPoint>& dst = open_ ? open_->points : before_first_;
  for (map::WorldPoint& p : f.points) {
    ++stats_.points;
    if (f.held_out) p.colored = false;
    if (!p.p.allFinite() || (config_.drop_uncolored && !p.colored)) {
      ++stats_.uncolored_dropped;
      continue;
    }
    dst.push_back(p);
  }
  if (kf) {
    if (kf->held_out) held_out_.push_back(*kf);
    if (open_ && !kf->held_out)
      open_->sky.append(
          sky_gaussians(*kf, camera_.intrinsics, config_.sky, config_.init.sh_degree, sky_index_));
    if (open_)
      open_->keyframes.push_back(std::move(*kf));
    else
      held_out_before_first_.push_back(std::move(*kf));  // only held-out ones come first
  }
}

void Mapper::continue_map(const map::Gaussians& existing, std::uint64_t next_keyframe_id,
                          std::uint64_t next_segment_id) {
  if (stats_.frames > 0 || finished_)
    throw std::logic_error("Mapper::continue_map after the first frame");
  policy_.continue_ids(next_keyframe_id, next_segment_id);
  // Every index sees every stored mean: far ones (the stored sky shell among them) are
  // looked up in the coarse and sky indices, near ones in the fine one.
  index_.insert(existing);
  far_index_.insert(existing);
  sky_index_.insert(existing);
}

void Mapper::move_world(const core::SE3& T) {
  const Eigen::Matrix3d R = T.rotation().matrix();
  const auto move_points = [&](std::vector<map::WorldPoint>& pts) {
    for (map::WorldPoint& p : pts) {
      p.p = T * p.p;
      p.cov = R * p.cov * R.transpose();
    }
  };
  move_points(before_first_);
  map::rigid_transform(held_out_before_first_, T);
  if (open_) {
    move_points(open_->points);
    map::rigid_transform(open_->keyframes, T);
    map::rigid_transform(open_->sky, T);
  }
  policy_.move_world(T);
}

void Mapper::finish() {
  if (finished_) return;
  policy_.finish();
  finished_ = true;
  if (open_) {
    OpenSegment seg = std::move(*open_);
    open_.reset();
    close(std::move(seg), nullptr);
  }
}

void Mapper::close(OpenSegment seg, const map::Keyframe* closing) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const map::Keyframe* opening = nullptr;
  const map::Keyframe* last_training = nullptr;
  std::size_t held = 0;
  for (const map::Keyframe& k : seg.keyframes) {
    if (k.held_out) {
      ++held;
      continue;
    }
    if (!opening) opening = &k;
    last_training = &k;
  }
  if (!opening) throw std::logic_error("Mapper: a segment without a training keyframe");
  const map::Keyframe* current = closing ? closing : last_training;

  SegmentReport r;
  r.segment_id = seg.id;
  r.opened_at = opening->stamp;
  r.position = opening->T_world_imu.translation();
  r.keyframes = seg.keyframes.size() - held;
  r.held_out = held;
  r.points = seg.points.size();

  map::Gaussians novel(config_.init.sh_degree);
  last_candidates_ = map::Gaussians(config_.init.sh_degree);
  if (!seg.points.empty()) {
    const VoxelPcaResult pca = compute_voxel_pca(seg.points, config_.pca);
    InitView cur{camera_at(*current), nullptr}, prev{camera_at(*opening), nullptr};
    FfmPrediction pred_cur, pred_prev;
    const bool use_model =
        ffm_ && (config_.variant == InitVariant::kFull || config_.variant == InitVariant::kNoPca);
    if (use_model) {
      const Rgb8View a(current->rgb, current->width, current->height, 3);
      const Rgb8View b(opening->rgb, opening->width, opening->height, 3);
      pred_cur = ffm_->predict(a, b);
      pred_prev = ffm_->predict(b, a);
      cur.prediction = &pred_cur;
      prev.prediction = &pred_prev;
    }
    CascadedInitResult init =
        cascaded_init(seg.points, pca, cur, prev, config_.init, config_.variant);
    r.candidates = init.gaussians.size();
    r.model = init.model_count;
    r.pca = init.pca_count;
    r.heuristic = init.heuristic_count;
    r.beta = init.beta;
    // Near candidates against the fine index, far ones against the coarse one; every
    // accepted mean joins both, so either rule sees all of the map.
    const Eigen::Vector3f eye = opening->T_world_camera.translation().cast<float>();
    const float far_sq = float(config_.insertion.far_distance_m * config_.insertion.far_distance_m);
    std::vector<std::uint8_t> keep(init.gaussians.size(), 0);
    for (std::size_t i = 0; i < keep.size(); ++i) {
      const Eigen::Vector3f& p = init.gaussians.means[i];
      const bool far = (p - eye).squaredNorm() > far_sq;
      if ((far ? far_index_ : index_).has_neighbor(p)) continue;
      keep[i] = 1;
      index_.insert(p);
      far_index_.insert(p);
    }
    last_candidates_ = init.gaussians;  // before de-duplication: the segment's whole view
    init.gaussians.keep_if(keep);
    novel = std::move(init.gaussians);
  }
  r.inserted = novel.size();
  r.sky = seg.sky.size();
  if (r.sky > 0) novel.append(seg.sky);
  r.init_ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();

  stats_.candidates += r.candidates;
  stats_.inserted += r.inserted;
  stats_.sky += r.sky;
  stats_.duplicates += r.candidates - r.inserted;
  stats_.model += r.model;
  stats_.pca += r.pca;
  stats_.heuristic += r.heuristic;
  stats_.init_ms += r.init_ms;
  ++stats_.segments;
  reports_.push_back(r);
  sink_(std::move(novel), std::uint32_t(seg.id), std::move(seg.keyframes), camera_.intrinsics);
}

}  // namespace rmgs::mapping
