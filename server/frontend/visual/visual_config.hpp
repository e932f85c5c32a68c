// Settings of the sparse direct photometric (visual) update and of its map of patches
// (FAST-LIVO2's VIO), with FAST-LIVO2's Avia values (PAPER.md) as defaults where they are
// known. Intensities are on the 0–255 scale throughout.
#pragma once

#include "core/config_node.hpp"
#include "frontend/visual/camera_calibration.hpp"

namespace rmgs::frontend {

// Patch side in pixels at every level: FAST-LIVO2 Avia vio.patch_size (PAPER.md: 8×8).
inline constexpr int kPatchSize = 8;
inline constexpr int kPatchArea = kPatchSize * kPatchSize;
// Side of the reference window stored per level (> kPatchSize, so that the 8×8 patch can be
// warped into the current view: scale changes up to about 1.5×).
inline constexpr int kRefSide = 16;
inline constexpr int kRefArea = kRefSide * kRefSide;
// Storage bound on pyramid levels per map point (VisualConfig::pyramid_levels ≤ this).
inline constexpr int kMaxPyramidLevels = 4;

struct VisualConfig {
  // --- update ---
  int pyramid_levels = 4;  // FAST-LIVO2 Avia vio.patch_pyrimid_level (PAPER.md: 4 levels)
  int max_iterations = 5;  // FAST-LIVO2 avia.yaml vio.max_iterations (not in PAPER.md): per level
  // Pixel noise variance, I². FAST-LIVO(2) Avia uses 100 with every pixel independent; the
  // 64 pixels of a patch are strongly correlated (bilinear sampling, blur, one shared warp),
  // so we count a patch as ~4 independent measurements: 100 × 64 / 4. With 100 the filter
  // over-trusts the patches and the visual update made ATE worse than LIO alone on the
  // campus presets (bench/bench_odometry.sh: 13 vs 2.5 mm on campus_loop); with 1600 it is
  // better everywhere and still fixes the corridor.
  double img_point_cov = 1600;
  // A point is an outlier when its mean squared patch error per pixel exceeds this after a
  // level converged: FAST-LIVO's Avia outlier_threshold (1000; its docs advise 500–1000 for
  // bright scenes, 50–250 for dark ones).
  double outlier_threshold = 1000;
  // Pixel Huber kernel: huber_scale × the median per-point RMS residual of the previous
  // equations (a robust scale, as SVO's alignment estimates it), within [1, huber_threshold].
  double huber_threshold = 20;      // own choice: at most 2σ of img_point_cov
  double huber_scale = 2.0;         // own choice
  bool estimate_exposure = true;    // FAST-LIVO2 avia.yaml vio.exposure_estimate_en (on)
  double converge_rot_rad = 1e-5;   // own choice: stop a level on |Δθ| below (× 4^level)
  double converge_pos_m = 1e-5;     // own choice: and |Δp| below (× 4^level)
  double converge_expo = 1e-5;      // own choice: and |Δτ| below (× 4^level)
  int min_points = 10;              // own choice: fewer inliers and the update is not applied
  double max_correction_m = 0.3;    // own choice: a larger position change is not applied
  double max_correction_deg = 5.0;  // own choice: a larger rotation change is not applied
  // Disagreement with the LiDAR: when the camera would move the pose by more than this many
  // squared σ of the prior (dᵀP⁻¹d over [δθ, δp]; in livo the prior is the LiDAR update's
  // posterior), its information is scaled down until it moves the pose exactly that far.
  // 0: off. 2 is what bench/bench_realism.sh chose (1–4 tried; docs/frontend.md, "LiDAR and
  // camera that disagree"): it limits 0.3–15 % of the images on the ideal presets.
  double max_correction_nis = 2.0;
  double min_depth_m = 0.1;  // own choice: nearer points (camera z) are not used
  // Occlusion: a map point is hidden when another map point (8 px z-buffer cells) or the
  // caller's depth image (5×5 window) is nearer by more than this. Own choice (FAST-LIVO
  // tests a depth map of the current scan in a similar way).
  double occlusion_margin_m = 0.5;

  // --- map ---
  int grid_cell_px = 40;               // FAST-LIVO's Avia grid_size: one point per cell
  int max_map_points = 2000;           // own choice: memory bound, oldest unseen evicted first
  int max_new_points_per_frame = 300;  // own choice: bound on points created per frame
  double min_shi_tomasi = 8;  // own choice: λ_min of the mean 5×5 structure tensor, I²/px²
  int max_consecutive_outliers = 3;  // own choice: a point rejected this often is dropped
  // A LiDAR point is not made a map point when the depths of the frame's LiDAR points within
  // ±8 px of it span more than this fraction of its depth (its patch would straddle an
  // occluding edge). Own choice (FAST-LIVO2 relies on its depth-continuity check instead).
  double depth_edge_ratio = 0.3;
  // The reference patch is re-sampled from a frame where the point was an inlier once the
  // depth ratio leaves [1/r, r] or the viewing direction turned by more than the angle
  // (the warp assumes a plane fronto-parallel to the reference camera, so oblique views
  // degrade with the change; FAST-LIVO2 warps with the LiDAR plane's normal).
  double refresh_depth_ratio = 1.2;  // own choice
  double refresh_angle_deg = 8.0;    // own choice

  // --- online camera calibration (`calibration` sub-section) ---
  CameraCalibrationConfig calibration;
};

// Throws std::invalid_argument naming the first field out of its range.
void validate(const VisualConfig& config);

// Reads a `visual` section with the keys named as the fields above. Absent keys keep the
// defaults; unknown keys and out-of-range values are core::ConfigError naming key and file.
VisualConfig parse_visual_config(const core::ConfigNode& section);

}  // namespace rmgs::frontend
