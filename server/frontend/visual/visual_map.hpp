// The sparse visual map: world points with a reference window (kRefSide², from which the 8×8
// patch is warped into the current view) on every pyramid level, created from the LiDAR
// points of camera frames (FAST-LIVO2's visual sparse map, simplified: one reference view per
// point, re-sampled when the view changed much).
// Positions in W, metres; intensities 0–255 as sampled in the reference frame.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/se3.hpp"
#include "frontend/state.hpp"
#include "frontend/visual/image_pyramid.hpp"
#include "frontend/visual/pinhole_camera.hpp"
#include "frontend/visual/rolling_shutter.hpp"
#include "frontend/visual/visual_config.hpp"

namespace rmgs::frontend {

struct VisualMapPoint {
  core::Vec3 p_world = core::Vec3::Zero();
  // Level l's kRefSide² reference window (centred on the point's reference pixel, row-major)
  // at [l·kRefArea, (l+1)·kRefArea); valid where bit l of level_mask is set (the window
  // fitted into that level of the reference image).
  std::array<float, kRefArea * kMaxPyramidLevels> windows{};
  std::uint32_t level_mask = 0;
  double ref_inv_exposure = 1.0;                      // τ of the reference frame
  core::SE3 ref_T_camera_world;                       // the reference view
  core::Vec3 ref_camera_centre = core::Vec3::Zero();  // W
  double ref_depth = 0;                               // z in the reference camera, m
  // The reference view's IMU pose (the first row's) and the camera time correction then,
  // with the motion there (bias-corrected rate in I, velocity in W): with them the reference
  // view is re-placed under the online calibration as it is now (reference_T_camera_world).
  core::SE3 ref_T_world_imu;
  double ref_time_correction_s = 0;
  core::Vec3 ref_omega_imu = core::Vec3::Zero();
  core::Vec3 ref_v_world = core::Vec3::Zero();
  std::uint64_t id = 0;
  std::int64_t created_frame = 0;
  std::int64_t last_seen_frame = 0;  // last frame in which it was an inlier (or created)
  int num_inlier_frames = 0;
  int consecutive_outliers = 0;
  // Set by the photometric update of frame `last_update_frame`: inlier there or not.
  std::int64_t last_update_frame = -1;
  bool last_update_inlier = false;
  float last_update_error = 0;  // its mean squared patch error there (level 0 if reached)

  const float* window(int level) const { return windows.data() + level * kRefArea; }
};

// The reference camera of p under the calibration of x (camera = the nominal corrected by x):
// the reference IMU pose moved along its motion by the change of the time correction since,
// composed with x's extrinsic. Equals p.ref_T_camera_world while the calibration is unchanged.
core::SE3 reference_T_camera_world(const VisualMapPoint& p, const PinholeCamera& camera,
                                   const NavState& x);

struct VisualMapAddStats {
  int added = 0;
  int refreshed = 0;   // reference patches re-sampled in this frame
  int evicted = 0;     // for the capacity bound
  int dropped = 0;     // too many consecutive outliers
  int candidates = 0;  // LiDAR points that projected into a free cell
};

class VisualMap {
 public:
  // Throws std::invalid_argument when the config fails validate().
  explicit VisualMap(VisualConfig config = {});

  const VisualConfig& config() const { return config_; }
  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const std::vector<VisualMapPoint>& points() const { return points_; }
  // For the photometric update's bookkeeping fields; do not reorder.
  std::vector<VisualMapPoint>& mutable_points() { return points_; }
  // Frames passed to add_frame so far; the update of the next frame is stamped with it.
  std::int64_t frame_index() const { return frame_index_; }

  // Ends a camera frame at the (updated) state x with the frame's pyramid `pyr` (the image
  // the update used) and its LiDAR points in W: drops points rejected
  // max_consecutive_outliers times in a row, re-samples the reference patches of this
  // frame's inliers whose view changed (refresh_depth_ratio / refresh_angle_deg), then adds
  // at most one point per free grid cell — the candidate of highest Shi-Tomasi score
  // (≥ min_shi_tomasi) among the LiDAR points projecting there, in front of the camera, not
  // hidden (more than occlusion_margin_m behind the nearest point of the cell), not at a
  // depth edge (depth_edge_ratio) and whose level-0 window fits — evicting the least recently seen
  // points to stay within max_map_points. A cell is taken when a map point projects into it and was
  // not an outlier in this frame's update. Then advances frame_index(). Allocates only when the map
  // grows. With a rolling shutter (motion, rolling_shutter.hpp) a reference patch is sampled
  // where the point's row saw it; cells and candidates are found at the stamp's pose.
  VisualMapAddStats add_frame(const ImagePyramid& pyr, const PinholeCamera& camera,
                              const NavState& x, const core::Vec3* world_points, std::size_t n,
                              const RowMotion& motion = {});

  void clear() { points_.clear(); }

 private:
  // Samples the windows of p seen at level-0 pixel u0 of pyr and sets level_mask. False
  // (p unchanged) when the level-0 window does not fit.
  bool sample_reference(const ImagePyramid& pyr, const Eigen::Vector2d& u0,
                        VisualMapPoint* p) const;
  std::size_t evict_least_recent(std::size_t count);

  VisualConfig config_;
  std::vector<VisualMapPoint> points_;
  std::int64_t frame_index_ = 0;
  std::uint64_t next_id_ = 0;
  // Scratch, reused between frames.
  struct Cell {
    float min_depth;
    float best_score;
    int best;  // index into the LiDAR points, −1 none
    bool taken;
  };
  std::vector<Cell> cells_;
  std::vector<int> order_;
  std::vector<float> block_min_, block_max_;  // LiDAR depth range per 4×4 px block
};

}  // namespace rmgs::frontend
