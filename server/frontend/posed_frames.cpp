#include "frontend/posed_frames.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "frontend/frame_assembly.hpp"
#include "frontend/lio/lio_update.hpp"
#include "frontend/state.hpp"

namespace rmgs::frontend {

void validate_pose_samples(const std::vector<PoseSample>& poses) {
  if (poses.empty()) throw std::invalid_argument("pose samples: none given");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const PoseSample& s = poses[i];
    const std::string at =
        "pose sample " + std::to_string(i) + " (stamp " + std::to_string(s.stamp) + " ns): ";
    if (!s.T_world_imu.translation().allFinite())
      throw std::invalid_argument(at + "translation not finite");
    const core::Quat& q = s.T_world_imu.rotation().quaternion();
    if (!q.coeffs().allFinite()) throw std::invalid_argument(at + "rotation not finite");
    if (std::abs(q.norm() - 1.0) > 1e-6)
      throw std::invalid_argument(at + "rotation quaternion not normalized (norm " +
                                  std::to_string(q.norm()) + ")");
    if (i > 0 && s.stamp <= poses[i - 1].stamp)
      throw std::invalid_argument(at + "stamp not after sample " + std::to_string(i - 1) + "'s (" +
                                  std::to_string(poses[i - 1].stamp) + " ns)");
  }
}

core::SE3 interpolate_pose(const std::vector<PoseSample>& poses, core::TimeNs t,
                           std::size_t* hint) {
  if (poses.empty() || t < poses.front().stamp || t > poses.back().stamp)
    throw std::out_of_range("interpolate_pose: time " + std::to_string(t) +
                            " ns outside the pose samples");
  if (poses.size() == 1) return poses.front().T_world_imu;
  std::size_t k = hint ? *hint : 0;
  const bool in_k = k + 1 < poses.size() && poses[k].stamp <= t && t <= poses[k + 1].stamp;
  if (!in_k) {
    const auto it =
        std::upper_bound(poses.begin(), poses.end(), t,
                         [](core::TimeNs v, const PoseSample& p) { return v < p.stamp; });
    k = std::min(static_cast<std::size_t>(it - poses.begin()) - 1, poses.size() - 2);
  }
  if (hint) *hint = k;
  const PoseSample& a = poses[k];
  const PoseSample& b = poses[k + 1];
  const double s = double(t - a.stamp) / double(b.stamp - a.stamp);
  const core::Vec3 p = (1.0 - s) * a.T_world_imu.translation() + s * b.T_world_imu.translation();
  const core::Quat q =
      a.T_world_imu.rotation().quaternion().slerp(s, b.T_world_imu.rotation().quaternion());
  return core::SE3(core::SO3(q), p);
}

PosedFrameBuilder::PosedFrameBuilder(const FrontendConfig& config, const sensors::SensorConfig& rig,
                                     std::vector<PoseSample> poses)
    : config_(config),
      rig_(rig),
      poses_(std::move(poses)),
      lidar_(rig.lidar_time_offset_ns),
      undistorter_(rig.camera) {
  validate_pose_samples(poses_);
}

void PosedFrameBuilder::push(const sensors::SensorPacket& packet, std::vector<FrontendFrame>* out) {
  if (const auto* s = std::get_if<sensors::ImuSample>(&packet)) {
    ++status_.imu_ignored;
    newest_ = std::max(newest_, s->stamp);
  } else if (const auto* l = std::get_if<sensors::LidarScan>(&packet)) {
    on_lidar(*l);
  } else if (const auto* c = std::get_if<sensors::CameraImage>(&packet)) {
    on_image(*c);
  }
  drain(out, false);
}

void PosedFrameBuilder::finish(std::vector<FrontendFrame>* out) {
  drain(out, true);
}

core::TimeNs PosedFrameBuilder::last_request_time() const {
  return requests_.empty() ? last_frame_ : requests_.back().t;
}

void PosedFrameBuilder::on_lidar(const sensors::LidarScan& scan) {
  lidar_.push(scan);
  const core::TimeNs start = scan.stamp + rig_.lidar_time_offset_ns;
  newest_ = std::max(newest_, start);
  if (lidar_first_ == INT64_MIN) lidar_first_ = start;
  const core::TimeNs last = last_request_time();
  if (!rig_.has_camera) {
    const core::TimeNs end = scan.end_stamp() + rig_.lidar_time_offset_ns;
    if (end > last) requests_.push_back({end, std::nullopt});
    return;
  }
  // Camera rig without images for a while (blackout, or none yet since the LiDAR started):
  // a LiDAR-only frame at this scan's start, as the Estimator's livo mode does.
  const core::TimeNs since = last != INT64_MIN ? last : lidar_first_;
  const auto timeout = static_cast<core::TimeNs>(config_.camera_timeout_s * 1e9);
  if (start - since > timeout) requests_.push_back({start, std::nullopt});
}

void PosedFrameBuilder::on_image(const sensors::CameraImage& image) {
  const core::TimeNs t = image.stamp + rig_.camera_time_offset_ns;
  newest_ = std::max(newest_, t);
  Request r{t, image};
  if (!rig_.has_camera) {
    skip(r, "the rig has no camera");
    return;
  }
  if (t <= last_request_time()) {
    skip(r, "not after the previous frame (its LiDAR points are handed out)");
    return;
  }
  requests_.push_back(std::move(r));
}

void PosedFrameBuilder::drain(std::vector<FrontendFrame>* out, bool final) {
  while (!requests_.empty()) {
    const Request& r = requests_.front();
    const bool ready = final || lidar_.latest_time() >= r.t ||
                       (newest_ != INT64_MIN && newest_ - r.t > kLidarWaitNs);
    if (!ready) break;
    const Request next = std::move(requests_.front());
    requests_.pop_front();
    process(next, out);
  }
}

void PosedFrameBuilder::skip(const Request& r, std::string why) {
  if (r.image)
    ++status_.images_skipped;
  else
    ++status_.scans_skipped;
  status_.last_skip = std::string(r.image ? "image" : "scan") + " at " + std::to_string(r.t) +
                      " ns skipped: " + why;
}

void PosedFrameBuilder::process(const Request& r, std::vector<FrontendFrame>* out) {
  using clock = std::chrono::steady_clock;
  auto mark = clock::now();
  const auto lap = [&mark] {
    const auto now = clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - mark).count();
    mark = now;
    return ms;
  };
  if (r.image && (lidar_first_ == INT64_MIN || r.t < lidar_first_)) {
    skip(r, "before the first LiDAR point");
    return;
  }
  const core::TimeNs first = poses_.front().stamp, last = poses_.back().stamp;
  if (r.t < first || r.t > last) {
    lidar_.cut(r.t);  // these points cannot be placed with a frame at r.t
    last_frame_ = r.t;
    skip(r, r.t < first ? "before the first pose sample" : "after the last pose sample");
    return;
  }
  cv::Mat rgb;
  if (r.image) {
    try {
      rgb = undistorter_.rgb(*r.image);
    } catch (const core::InputError& e) {
      skip(r, e.what());  // its points go to the next frame
      return;
    }
  }
  last_frame_ = r.t;
  FrontendFrame f;
  f.timing.image = lap();

  // Undistortion with the given poses: p_I(t) = T_W_I(t)⁻¹ T_W_I(t_j) T_I_L p_L for a point
  // measured at t_j, after the Estimator's blind-range and no-return filters.
  std::size_t hint = 0;
  const core::SE3 T_world_imu = interpolate_pose(poses_, r.t, &hint);
  const core::SE3 T_imu_world = T_world_imu.inverse();
  const sensors::LidarScan cut = lidar_.cut(r.t);
  const double blind2 = rig_.lidar_blind_range_m * rig_.lidar_blind_range_m;
  std::vector<core::Vec3> pts;
  std::vector<float> intensity;
  pts.reserve(cut.points.size());
  intensity.reserve(cut.points.size());
  for (const sensors::LidarPoint& lp : cut.points) {
    const core::Vec3 p_l(lp.x, lp.y, lp.z);
    if (!p_l.allFinite() || (lp.x == 0.f && lp.y == 0.f && lp.z == 0.f)) continue;
    if (p_l.squaredNorm() < blind2) continue;
    const core::TimeNs tj =
        cut.stamp + static_cast<core::TimeNs>(lp.offset_ns) + rig_.lidar_time_offset_ns;
    if (tj < first || tj > last) {
      ++status_.points_outside_poses;
      continue;
    }
    const core::SE3 T_world_imu_j = interpolate_pose(poses_, tj, &hint);
    pts.push_back(T_imu_world * (T_world_imu_j * (rig_.T_imu_lidar * p_l)));
    intensity.push_back(lp.intensity);
  }
  const LioScan scan = prepare_lio_scan(pts, rig_.T_imu_lidar, config_.lio, &intensity);
  f.timing.undistort = lap();

  // The frame as the Estimator's step 7 assembles it, with the given pose taken as exact.
  Belief b;
  b.x.stamp = r.t;
  b.x.R_world_imu = T_world_imu.rotation();
  b.x.p_world_imu = T_world_imu.translation();
  b.P.setZero();
  b.P.topLeftCorner<6, 6>() = core::Mat6::Identity() * kPoseVariance;
  const core::TimeNs ta = std::max(first, r.t - kVelocityHalfWindowNs);
  const core::TimeNs tb = std::min(last, r.t + kVelocityHalfWindowNs);
  if (tb > ta)
    b.x.v_world =
        (interpolate_pose(poses_, tb).translation() - interpolate_pose(poses_, ta).translation()) /
        core::to_seconds(tb - ta);
  const std::vector<VoxelPoint> world = world_voxel_points(scan, b);
  f.frame_id = next_frame_id_++;
  f.stamp = r.t;
  f.T_world_imu = T_world_imu;
  f.pose_cov = b.P.topLeftCorner<6, 6>();
  f.v_world = b.x.v_world;
  f.lio_accepted = true;
  const std::vector<core::Vec3> out_world = set_frame_points(f, scan, world);
  if (r.image) {
    // The depth image from every undistorted point (before downsampling), as the Estimator.
    std::vector<float> depth = depth_image(rig_.camera, rig_.T_imu_camera.inverse(), pts);
    attach_frame_image(f, rgb, std::move(depth), out_world, r.image->held_out, rig_.camera,
                       rig_.T_imu_camera, config_.color_occlusion_m);
  } else if (rig_.has_camera) {
    ++status_.lidar_only_frames;
  }
  f.timing.output = lap();
  ++status_.frames;
  status_.points += f.points.size();
  out->push_back(std::move(f));
}

}  // namespace rmgs::frontend
