#include "frontend/visual/visual_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rmgs::frontend {

VisualMap::VisualMap(VisualConfig config) : config_(config) {
  validate(config_);
  points_.reserve(static_cast<std::size_t>(config_.max_map_points));
}

bool VisualMap::sample_reference(const ImagePyramid& pyr, const Eigen::Vector2d& u0,
                                 VisualMapPoint* p) const {
  if (pyr.empty()) return false;
  float* w = p->windows.data();
  if (!sample_window(pyr.level(0), u0.x(), u0.y(), w)) return false;
  std::uint32_t mask = 1;
  const int levels = std::min(pyr.levels(), config_.pyramid_levels);
  for (int l = 1; l < levels; ++l) {
    const Eigen::Vector2d ul = to_level(u0, l);
    if (sample_window(pyr.level(l), ul.x(), ul.y(), w + l * kRefArea)) mask |= 1u << l;
  }
  p->level_mask = mask;
  return true;
}

std::size_t VisualMap::evict_least_recent(std::size_t count) {
  count = std::min(count, points_.size());
  if (count == 0) return 0;
  // Least recently seen first, then the fewest inlier frames, then the oldest.
  const auto worse = [](const VisualMapPoint& a, const VisualMapPoint& b) {
    if (a.last_seen_frame != b.last_seen_frame) return a.last_seen_frame < b.last_seen_frame;
    if (a.num_inlier_frames != b.num_inlier_frames)
      return a.num_inlier_frames < b.num_inlier_frames;
    return a.id < b.id;
  };
  std::nth_element(points_.begin(), points_.begin() + static_cast<std::ptrdiff_t>(count - 1),
                   points_.end(), worse);
  points_.erase(points_.begin(), points_.begin() + static_cast<std::ptrdiff_t>(count));
  return count;
}

namespace {

// Level-0 px: a reference shifted further by the calibration is re-sampled (its 16² window
// leaves an 8² patch about 4 px of room).
constexpr double kMaxReferenceShiftPx = 2.0;

// The reference view's fields of p: the frame at state x (its first row at T_world_imu),
// seen from T_cw at depth z.
void set_reference_view(const NavState& x, const core::SE3& T_world_imu, const core::SE3& T_cw,
                        double depth, const RowMotion& motion, VisualMapPoint* p) {
  p->ref_T_world_imu = T_world_imu;
  p->ref_time_correction_s = x.camera_time_correction_s;
  p->ref_inv_exposure = x.inv_exposure;
  p->ref_T_camera_world = T_cw;
  p->ref_camera_centre = T_cw.inverse().translation();
  p->ref_depth = depth;
  p->ref_omega_imu = motion.omega_imu;
  p->ref_v_world = x.v_world;
}

}  // namespace

core::SE3 reference_T_camera_world(const VisualMapPoint& p, const PinholeCamera& camera,
                                   const NavState& x) {
  const double dt = x.camera_time_correction_s - p.ref_time_correction_s;
  const core::SE3 T_wi = dt == 0
                             ? p.ref_T_world_imu
                             : moved_along(p.ref_T_world_imu, p.ref_omega_imu, p.ref_v_world, dt);
  return camera.T_camera_imu() * T_wi.inverse();
}

VisualMapAddStats VisualMap::add_frame(const ImagePyramid& pyr, const PinholeCamera& nominal,
                                       const NavState& x, const core::Vec3* world_points,
                                       std::size_t n, const RowMotion& motion) {
  VisualMapAddStats st;
  const std::int64_t frame = frame_index_++;
  if (pyr.empty() || nominal.width() <= 0) return st;
  const PinholeCamera camera = nominal.corrected(x);  // the online calibration in effect
  // Where the row that saw p_w saw it (the stamp's projection without a rolling shutter).
  const RowPoses rows(camera, motion, x);
  const core::SE3 T_wi = rows.first_row_T_world_imu();
  const core::SE3 T_cw = camera.T_camera_imu() * T_wi.inverse();
  const core::Vec3 centre = T_cw.inverse().translation();
  const auto seen_at = [&](const core::Vec3& p_w) {
    return camera.project(camera.T_camera_imu() * rows.at(p_w).p_i);
  };

  // Points rejected too often in a row are dropped.
  const auto drop_it = std::remove_if(points_.begin(), points_.end(), [&](const auto& p) {
    return p.consecutive_outliers >= config_.max_consecutive_outliers;
  });
  st.dropped = static_cast<int>(points_.end() - drop_it);
  points_.erase(drop_it, points_.end());

  // Grid over the image.
  const int cell = config_.grid_cell_px;
  const int gw = (pyr.width() + cell - 1) / cell, gh = (pyr.height() + cell - 1) / cell;
  cells_.assign(static_cast<std::size_t>(gw * gh),
                Cell{std::numeric_limits<float>::infinity(), -1.0f, -1, false});
  const auto cell_of = [&](const Eigen::Vector2d& u) {
    return static_cast<std::size_t>(int(u.y()) / cell * gw + int(u.x()) / cell);
  };

  const double cos_refresh = std::cos(config_.refresh_angle_deg * M_PI / 180.0);
  for (VisualMapPoint& p : points_) {
    const core::Vec3 p_c = T_cw * p.p_world;
    if (p_c.z() < config_.min_depth_m) continue;
    const Eigen::Vector2d u = camera.project(p_c);
    if (!camera.in_image(u)) continue;
    const bool tested = p.last_update_frame == frame;
    if (tested && !p.last_update_inlier) continue;  // an outlier does not hold its cell
    cells_[cell_of(u)].taken = true;
    if (!tested) continue;
    // Re-sample the reference of an inlier whose view changed, or whose reference pixel the
    // online calibration has moved far within its window since it was sampled.
    const double ratio = p_c.z() / p.ref_depth;
    const core::Vec3 d_now = (p.p_world - centre).normalized();
    const core::Vec3 d_ref = (p.p_world - p.ref_camera_centre).normalized();
    const core::Vec3 pr = reference_T_camera_world(p, camera, x) * p.p_world;
    const core::Vec3 pr_then = p.ref_T_camera_world * p.p_world;
    const bool moved = pr.z() > 0 && pr_then.z() > 0 &&
                       (camera.project(pr) - camera.project(pr_then)).norm() > kMaxReferenceShiftPx;
    if (ratio < config_.refresh_depth_ratio && ratio > 1.0 / config_.refresh_depth_ratio &&
        d_now.dot(d_ref) >= cos_refresh && !moved)
      continue;
    if (sample_reference(pyr, seen_at(p.p_world), &p)) {
      set_reference_view(x, T_wi, T_cw, p_c.z(), motion, &p);
      ++st.refreshed;
    }
  }

  // Candidates: nearest depth per free cell, then the best score among the unhidden ones.
  const cv::Mat& img0 = pyr.level(0);
  constexpr int kBlock = 4, kReach = 2;  // blocks within ±8 px
  const int bw = (pyr.width() + kBlock - 1) / kBlock, bh = (pyr.height() + kBlock - 1) / kBlock;
  block_min_.assign(static_cast<std::size_t>(bw * bh), std::numeric_limits<float>::infinity());
  block_max_.assign(static_cast<std::size_t>(bw * bh), 0.0f);
  const auto at_depth_edge = [&](const Eigen::Vector2d& u, double z) {
    const int bx = int(u.x()) / kBlock, by = int(u.y()) / kBlock;
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (int y = std::max(0, by - kReach); y <= std::min(bh - 1, by + kReach); ++y)
      for (int x = std::max(0, bx - kReach); x <= std::min(bw - 1, bx + kReach); ++x) {
        const std::size_t k = static_cast<std::size_t>(y * bw + x);
        lo = std::min(lo, block_min_[k]);
        hi = std::max(hi, block_max_[k]);
      }
    return hi - lo > config_.depth_edge_ratio * z;
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < n; ++i) {
      const core::Vec3 p_c = T_cw * world_points[i];
      if (!(p_c.z() >= config_.min_depth_m)) continue;
      const Eigen::Vector2d u = camera.project(p_c);
      if (!camera.in_image(u)) continue;
      const float z = static_cast<float>(p_c.z());
      if (pass == 0) {
        const std::size_t k =
            static_cast<std::size_t>(int(u.y()) / kBlock * bw + int(u.x()) / kBlock);
        block_min_[k] = std::min(block_min_[k], z);
        block_max_[k] = std::max(block_max_[k], z);
      }
      if (!window_fits(img0, u.x(), u.y())) continue;
      Cell& c = cells_[cell_of(u)];
      if (c.taken) continue;
      if (pass == 0) {
        c.min_depth = std::min(c.min_depth, z);
        continue;
      }
      if (z > c.min_depth + config_.occlusion_margin_m || at_depth_edge(u, z)) continue;
      ++st.candidates;
      const float score = static_cast<float>(shi_tomasi_score(
          img0, static_cast<int>(std::lround(u.x())), static_cast<int>(std::lround(u.y()))));
      if (score >= config_.min_shi_tomasi && score > c.best_score) {
        c.best_score = score;
        c.best = static_cast<int>(i);
      }
    }
  }

  order_.clear();
  for (std::size_t k = 0; k < cells_.size(); ++k)
    if (cells_[k].best >= 0) order_.push_back(static_cast<int>(k));
  std::sort(order_.begin(), order_.end(), [&](int a, int b) {
    return cells_[std::size_t(a)].best_score > cells_[std::size_t(b)].best_score;
  });
  const std::size_t cap = static_cast<std::size_t>(config_.max_map_points);
  const std::size_t n_new =
      std::min({order_.size(), static_cast<std::size_t>(config_.max_new_points_per_frame), cap});
  if (points_.size() + n_new > cap)
    st.evicted = static_cast<int>(evict_least_recent(points_.size() + n_new - cap));

  for (std::size_t k = 0; k < n_new; ++k) {
    const core::Vec3& p_w = world_points[cells_[std::size_t(order_[k])].best];
    const core::Vec3 p_c = T_cw * p_w;
    VisualMapPoint p;
    p.p_world = p_w;
    if (!sample_reference(pyr, seen_at(p_w), &p)) continue;
    set_reference_view(x, T_wi, T_cw, p_c.z(), motion, &p);
    p.id = next_id_++;
    p.created_frame = p.last_seen_frame = frame;
    points_.push_back(p);
    ++st.added;
  }
  return st;
}

}  // namespace rmgs::frontend
