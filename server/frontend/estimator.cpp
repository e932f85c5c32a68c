#include "frontend/estimator.hpp"

#include <chrono>
#include <cmath>
#include <future>

#include "core/log.hpp"
#include "frontend/frame_assembly.hpp"
#include "frontend/imu/rig_imu.hpp"
#include "frontend/lidar/point_covariance.hpp"
#include "frontend/lio/lio_update.hpp"

namespace rmgs::frontend {

namespace {
FrontendConfig effective(FrontendConfig c, const sensors::SensorConfig& rig) {
  if (c.mode == FrontendMode::kLivo && !rig.has_camera) {
    spdlog::warn("front-end: livo mode asked for, but rig '{}' has no camera: running lio",
                 rig.name);
    c.mode = FrontendMode::kLio;
  }
  return c;
}

}  // namespace

Estimator::Estimator(const FrontendConfig& config, const sensors::SensorConfig& rig)
    : config_(effective(config, rig)),
      rig_(rig),
      propagation_(rig_propagation(config.propagation, rig)),
      init_(config.imu_init, rig.accel_unit),
      undistortion_(undistortion_config_from(rig)),
      map_(config.voxel_map),
      lidar_(rig.lidar_time_offset_ns),
      undistorter_(rig.camera),
      calibration_(config.visual.calibration.trace_period_s) {
  status_.init_message = init_.status().message;
  if (config_.mode == FrontendMode::kLivo)
    visual_ = std::make_unique<VisualUpdate>(config_.visual, rig.camera, rig.T_imu_camera,
                                             rig.camera_rolling_shutter_readout_ns * 1e-9);
}

Estimator::~Estimator() {
  if (map_job_.valid()) map_job_.wait();
}

void Estimator::push(const sensors::SensorPacket& packet, std::vector<FrontendFrame>* out) {
  if (const auto* s = std::get_if<sensors::ImuSample>(&packet))
    on_imu(*s);
  else if (const auto* l = std::get_if<sensors::LidarScan>(&packet))
    on_lidar(*l);
  else if (const auto* c = std::get_if<sensors::CameraImage>(&packet))
    on_image(*c);
  drain(out, false);
}

void Estimator::finish(std::vector<FrontendFrame>* out) {
  drain(out, true);
  join_map_update();
}

void Estimator::join_map_update() {
  if (!map_job_.valid()) return;
  map_job_.get();  // rethrows what the insertion threw
  status_.free_space_rays += map_job_free_space_.rays;
  status_.map_planes_cleared += map_job_free_space_.planes_cleared;
  status_.map_voxels_cleared += map_job_free_space_.voxels_cleared;
  status_.map_voxels = map_.num_voxels();
  if (++map_updates_ % 10 == 1) status_.map_bytes = map_.stats().bytes;  // a walk: not per frame
}

void Estimator::on_imu(const sensors::ImuSample& s) {
  if (s.stamp <= imu_latest_) return;  // out of order: the stream check upstream counts it
  imu_latest_ = s.stamp;
  imu_.push_back(s);
  if (have_belief_) return;
  if (init_.add(s)) {
    const ImuInitResult& r = init_.result();
    belief_ = r.belief;
    // lio never looks at the camera: nothing of its calibration is estimated.
    set_calibration_prior(
        visual_ ? config_.visual.calibration : CameraCalibrationConfig{false, false, false},
        &belief_);
    set_lidar_extrinsic_prior(config_.lio, &belief_);
    last_good_ = belief_;
    propagator_ = std::make_unique<ImuPropagator>(propagation_, r.accel_scale);
    check_imu_stream(imu_, rig_);
    have_belief_ = true;
    status_.initialized = true;
    initialized_at_ = s.stamp;
    status_.init_message = init_.status().message;
    spdlog::info("front-end: IMU initialized from {} samples, |g| = {:.3f} m/s², accel in {}{}",
                 r.samples_used, r.gravity_norm, r.unit == sensors::AccelUnit::kG ? "g" : "m/s²",
                 r.forced ? " (timeout: the window was not static)" : "");
  } else {
    status_.init_message = init_.status().message;
  }
}

void Estimator::on_lidar(const sensors::LidarScan& scan) {
  lidar_.push(scan);
  const core::TimeNs start = scan.stamp + rig_.lidar_time_offset_ns;
  const core::TimeNs last = requests_.empty() ? last_update_ : requests_.back().t;
  if (config_.mode == FrontendMode::kLio) {
    const core::TimeNs end = scan.end_stamp() + rig_.lidar_time_offset_ns;
    if (end > last) requests_.push_back({end, std::nullopt});
    return;
  }
  // livo: without images the points pile up; after camera_timeout_s update on LiDAR alone.
  const auto timeout = static_cast<core::TimeNs>(config_.camera_timeout_s * 1e9);
  if (last != INT64_MIN && start - last > timeout) {
    requests_.push_back({start, std::nullopt});
    ++status_.lidar_only_updates;
  }
}

void Estimator::on_image(const sensors::CameraImage& im) {
  if (config_.mode != FrontendMode::kLivo) return;
  // The update time from the time offset as estimated now; the visual update accounts for
  // what the estimate moves until then (RowMotion::scheduled_time_correction_s).
  const core::TimeNs correction_ns =
      have_belief_ ? std::llround(belief_.x.camera_time_correction_s * 1e9) : 0;
  const core::TimeNs t = im.stamp + rig_.camera_time_offset_ns + correction_ns;
  const core::TimeNs last = requests_.empty() ? last_update_ : requests_.back().t;
  if (t <= last) {
    ++status_.images_dropped;
    return;
  }
  requests_.push_back({t, im, double(correction_ns) * 1e-9});
}

bool Estimator::ready(const Request& r) const {
  return imu_latest_ >= r.t && lidar_.latest_time() >= r.t;
}

void Estimator::drain(std::vector<FrontendFrame>* out, bool final) {
  while (!requests_.empty() && (final || ready(requests_.front()))) {
    const Request r = std::move(requests_.front());
    requests_.pop_front();
    process(r, out);
  }
}

bool Estimator::calibration_estimated_at(core::TimeNs t) const {
  const CameraCalibrationConfig& c = config_.visual.calibration;
  return visual_ && calibration_.held_at() == 0 &&
         (c.estimate_rotation || c.estimate_translation || c.estimate_time_offset) &&
         1e-9 * double(t - initialized_at_) >= c.settle_s;
}

void Estimator::recover(FrontendFrame& f, const char* why) {
  const core::TimeNs t = belief_.x.stamp;
  const bool hold_calibration =
      config_.visual.calibration.hold_after_reset && calibration_estimated_at(t);
  if (hold_calibration) {
    // The last good state's calibration may already be on its way out: back to the prior,
    // in the state a later reset would return to as well.
    set_calibration_prior(config_.visual.calibration, &last_good_);
    calibration_.mark_held(t);
  }
  belief_ = last_good_;
  belief_.x.stamp = t;
  // The reset state is stale by the time since it was good: widen the pose and velocity so
  // the next LiDAR update's first association (gated by the prior) can find the map again.
  belief_.P.block<3, 3>(kRot, kRot) += core::Mat3::Identity() * config_.recovery_rot_var;
  belief_.P.block<3, 3>(kPos, kPos) += core::Mat3::Identity() * config_.recovery_pos_var;
  belief_.P.block<3, 3>(kVel, kVel) += core::Mat3::Identity() * config_.recovery_vel_var;
  f.recovered = true;
  f.lio_accepted = false;
  f.note = why;
  ++status_.recoveries;
  spdlog::warn("front-end: {} at t = {:.3f} s: reset to the last good state", why,
               double(t) * 1e-9);
  if (hold_calibration)
    spdlog::warn(
        "front-end: the camera calibration was being estimated when the front-end diverged: "
        "held at sensors.yaml's values from now on (if this rig's LiDAR constrains the "
        "attitude poorly, set visual.calibration.estimate_rotation: false)");
}

void Estimator::count_imu_trouble(const PropagationResult& prop, core::TimeNs t) {
  status_.imu_skipped += std::uint64_t(prop.skipped_samples);
  if (prop.long_gaps == 0) return;
  status_.imu_long_gaps += std::uint64_t(prop.long_gaps);
  // Integrated anyway, but a gap this long makes the prior as uncertain as the noise allows.
  spdlog::warn("front-end: {} IMU gap(s) longer than max_gap_s {} s before t = {:.3f} s",
               prop.long_gaps, propagation_.max_gap_s, double(t) * 1e-9);
}

void Estimator::check_divergence(FrontendFrame& f, bool lio_diverged, core::TimeNs t) {
  const double pos_std = std::sqrt(std::max(0.0, belief_.P.block<3, 3>(kPos, kPos).trace()));
  const double since_good_s = double(t - last_good_.x.stamp) * 1e-9;
  const bool velocity_mismatch =
      f.lio_accepted && since_good_s > 0 &&
      (belief_.x.v_world - (belief_.x.p_world_imu - last_good_.x.p_world_imu) / since_good_s)
              .norm() > config_.max_velocity_mismatch_mps;
  if (lio_diverged)
    recover(f, "LiDAR correction far beyond the prior's uncertainty");
  else if (velocity_mismatch)
    recover(f, "velocity inconsistent with the LiDAR-corrected motion");
  else if (!belief_.P.allFinite() || !belief_.x.p_world_imu.allFinite())
    recover(f, "non-finite state");
  else if (belief_.x.v_world.norm() > config_.max_speed_mps)
    recover(f, "speed beyond max_speed_mps");
  else if (pos_std > config_.max_position_std_m)
    recover(f, "position uncertainty beyond max_position_std_m");
}

// The visual update must not speak for the LiDAR extrinsic (Schmidt-style: a considered
// state): its map points are LiDAR points placed with the extrinsic of their time, so it
// would read the current extrinsic as confirmed (σ collapsed to 0.001° on small_loop and
// the estimate never moved). Its estimate and variance stay as the LiDAR update left them;
// its correlations with the rest are dropped (a block-diagonal split keeps P positive).
Estimator::LidarExtrinsicBlock Estimator::lidar_extrinsic_block() const {
  return {belief_.x.lidar_correction(), belief_.P.block<6, 6>(kLidRot, kLidRot)};
}

void Estimator::restore_lidar_extrinsic(const LidarExtrinsicBlock& before) {
  const LioUpdateConfig& c = config_.lio;
  if (!c.estimate_extrinsic_rotation && !c.estimate_extrinsic_translation) return;
  belief_.x.lidar_rot_correction = before.correction.rotation();
  belief_.x.lidar_pos_correction = before.correction.translation();
  set_prior_block<6>(kLidRot, before.P, &belief_.P);  // correlations with the rest dropped
}

core::SE3 Estimator::frame_T_imu_camera(const Request& r) const {
  const NavState& x = belief_.x;
  const double dt0 = x.camera_time_correction_s - r.scheduled_time_correction_s;
  // I at the image's time seen from I at the stamp (rolling_shutter.hpp's motion model).
  const core::SE3 T_wi = x.T_world_imu();
  const core::SE3 T_stamp_image = T_wi.inverse() * moved_along(T_wi, body_rate(), x.v_world, dt0);
  return T_stamp_image * rig_.T_imu_camera * x.camera_correction();
}

// The rate at the update time, for a rolling shutter's rows: the last sample at or before it
// (imu_ keeps it), bias removed.
core::Vec3 Estimator::body_rate() const {
  return imu_.empty() ? core::Vec3::Zero() : core::Vec3(imu_.front().gyro - belief_.x.gyro_bias);
}

void Estimator::process(const Request& r, std::vector<FrontendFrame>* out) {
  last_update_ = r.t;
  if (!have_belief_ || r.t <= belief_.x.stamp) {
    lidar_.cut(r.t);  // points before initialization cannot be placed
    if (r.image) ++status_.images_dropped;
    return;
  }
  using clock = std::chrono::steady_clock;
  auto mark = clock::now();
  const auto lap = [&mark] {
    const auto now = clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - mark).count();
    mark = now;
    return ms;
  };
  FrontendFrame f;
  // 1. Forward propagation to the update time, recording the IMU poses.
  const std::vector<sensors::ImuSample> imu(imu_.begin(), imu_.end());
  const PropagationResult prop = propagator_->propagate(belief_, imu, r.t);
  count_imu_trouble(prop, r.t);
  while (imu_.size() > 1 && imu_[1].stamp <= r.t)
    imu_.pop_front();  // keep the last sample at or before t: the next step starts from it
  f.timing.propagate = lap();

  // 2. Backward propagation of the points cut at t.
  const sensors::LidarScan cut = lidar_.cut(r.t);
  const UndistortedScan und = undistort_scan(cut, prop.poses, r.t, undistortion_);
  std::vector<core::Vec3> pts(und.points.size());
  std::vector<float> intensity(und.points.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = und.points[i].p_imu;
    intensity[i] = und.points[i].intensity;
  }
  const LioScan scan = prepare_lio_scan(pts, rig_.T_imu_lidar, config_.lio, &intensity);
  const FreeSpaceConfig& free_space = config_.voxel_map.free_space;
  std::vector<FreeSpaceRay> rays;  // in I at r.t; moved to W with the updated pose
  if (free_space.enabled)
    rays = select_free_space_rays(und, prop.poses, rig_.T_imu_lidar, free_space.rays_per_scan);
  f.timing.undistort = lap();

  // 3. LiDAR update.
  join_map_update();  // the previous frame's points are in the map from here on
  const bool first_map = map_.num_voxels() == 0;
  bool lio_diverged = false;
  if (!first_map) {
    const LioUpdateStats st = lio_update(scan, map_, config_.lio, belief_);
    f.lio_accepted = st.accepted;
    f.lio_downweighted = st.downweighted;
    status_.lio_downweighted += st.downweighted;
    if (!st.accepted) {
      f.note = st.reason;
      ++status_.lio_rejected;
    }
    lio_diverged = st.diverged;
  }
  f.timing.lio = lap();
  // 4. Divergence checks.
  check_divergence(f, lio_diverged, r.t);

  // 5. Visual update at the same time, after the LiDAR update (livo). The points are in I at
  // the update time, so their depth image does not depend on the (updated) world pose.
  cv::Mat rgb;
  std::vector<float> depth;
  if (r.image) {
    rgb = undistorter_.rgb(*r.image);
    // The points with the LiDAR extrinsic as estimated (the identity unless lio estimates it).
    const core::SE3 lidar_fix = belief_.x.lidar_correction();
    if (!lidar_fix.translation().isZero(0) || !lidar_fix.rotation().matrix().isIdentity(0))
      for (core::Vec3& p : pts)
        p = lidar_fix * p;
    depth = depth_image(rig_.camera, (rig_.T_imu_camera * belief_.x.camera_correction()).inverse(),
                        pts);
    f.timing.image = lap();
    // Held-out views are evaluation data: the front-end does not track on them either.
    if (visual_ && !f.recovered && !r.image->held_out) {
      const cv::Mat depth_mat(rgb.rows, rgb.cols, CV_32FC1, depth.data());
      const LidarExtrinsicBlock lidar_before = lidar_extrinsic_block();
      const VisualUpdateStats vs =
          visual_->update(rgb, belief_, depth_mat, body_rate(), r.scheduled_time_correction_s,
                          calibration_estimated_at(r.t));
      f.visual_applied = vs.applied;
      if (vs.applied) {
        restore_lidar_extrinsic(lidar_before);
        ++status_.visual_applied;
        if (vs.information_scale < 1) ++status_.visual_limited;
        calibration_.add(
            calibration_sample(belief_, rig_.T_imu_camera, rig_.camera_time_offset_ns));
      }
      f.timing.visual = lap();
    }
  }

  // 6. Map update with the points at the updated pose (also the frame's output points).
  const std::vector<VoxelPoint> world_scan = world_voxel_points(scan, belief_);
  // Only confirmed poses grow the map: points placed by an unconfirmed prior would corrupt
  // it for every later update.
  // The insertion runs in the background while the frame is assembled and the next packets
  // arrive; the next LiDAR update waits for it.
  if ((f.lio_accepted || first_map) && !f.recovered && !world_scan.empty()) {
    map_job_ = std::async(std::launch::async, [this, pts = world_scan, at = belief_.x.p_world_imu,
                                               beams = to_world(rays, belief_.x.T_world_imu())] {
      map_job_free_space_ = map_.update(pts, beams);
      map_.slide(at);
    });
  }
  if (f.lio_accepted || first_map) last_good_ = belief_;
  f.timing.map = lap();

  // 7. The frame: the downsampled points in W with their covariances and colours; the
  // depth image from every point.
  f.frame_id = next_frame_id_++;
  f.stamp = r.t;
  f.T_world_imu = belief_.x.T_world_imu();
  f.pose_cov = belief_.P.topLeftCorner<6, 6>();
  f.v_world = belief_.x.v_world;
  const std::vector<core::Vec3> out_world = set_frame_points(f, scan, world_scan);
  f.timing.output = lap();
  if (r.image) {
    attach_frame_image(f, rgb, std::move(depth), out_world, r.image->held_out, rig_.camera,
                       frame_T_imu_camera(r), config_.color_occlusion_m);
    if (visual_ && !r.image->held_out)  // new map points
      visual_->add_frame(rgb, belief_.x, out_world, body_rate(), r.scheduled_time_correction_s);
    f.timing.output += lap();
  }
  ++status_.frames;
  if (!f.note.empty()) status_.last_note = f.note;
  out->push_back(std::move(f));
}

}  // namespace rmgs::frontend
