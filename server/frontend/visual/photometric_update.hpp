// The sparse direct photometric update of the IESKF (FAST-LIVO2's VIO update): for the map
// points visible at the prior, the residual of every pixel of their 8×8 patches,
//   r = τ_ref·I_ref − τ·I_cur(u(x) + offset)            (r = z − h(x), intensities 0–255)
// with h's Jacobian τ·∇I_cur·∂u/∂[δθ, δp] on the pose and I_cur on the inverse exposure τ,
// is minimized together with the prior by ieskf_iterate, coarse to fine over the pyramid.
// The current patch is sampled on an axis-aligned 8×8 grid at every level; the reference is
// warped to it once per update with the affine map of the reference view to the prior's view
// for a plane fronto-parallel to the reference camera (FAST-LIVO2 uses the LiDAR plane's
// normal instead), resampled from the point's stored kRefSide² window.
//
// Online camera calibration (camera_calibration.hpp): the reference patch was itself
// sampled where the calibration in effect then projected the point, so a calibration error
// shifts the reference and the current patch alike and only their difference is observed
// (parallax between the two views, a change of motion for the time offset). The calibration
// columns are therefore ∂u_cur/∂c − A·∂u_ref/∂c, with A the reference-to-current warp; with
// the current side alone the filter would read the agreement of two equally wrong patches
// as proof of the nominal calibration (tried: it converged to 0.04° of a 0.5° error with σ
// 0.001°, and invented a 3 ms time offset).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "frontend/ieskf_update.hpp"
#include "frontend/visual/image_pyramid.hpp"
#include "frontend/visual/pinhole_camera.hpp"
#include "frontend/visual/rolling_shutter.hpp"
#include "frontend/visual/visual_map.hpp"

namespace rmgs::frontend {

enum class VisualOutcome {
  kApplied,             // belief replaced by the posterior
  kNoImage,             // empty pyramid
  kEmptyMap,            // nothing to track yet
  kTooFewPoints,        // fewer than min_points visible or inliers
  kSolveFailed,         // the IESKF system was not positive definite
  kCorrectionTooLarge,  // the result moved the pose by more than max_correction_*
};

struct VisualUpdateStats {
  VisualOutcome outcome = VisualOutcome::kNoImage;
  bool applied = false;
  int map_points = 0;
  int visible = 0;             // at the prior: in front, inside the image, not occluded, warpable
  int occluded = 0;            // hidden by a nearer map point or the depth image
  int used = 0;                // inliers in the final (level-0) equations
  int outliers = 0;            // rejected by their mean squared patch error after a level converged
  int iterations = 0;          // IESKF steps over all levels
  int levels = 0;              // pyramid levels used
  double final_rms_error = 0;  // RMS pixel residual of the inliers at the result, level 0
  double correction_pos_m = 0;  // |result ⊟ prior| position part, m
  double correction_rot_rad = 0;
  // (result ⊟ prior)ᵀ P⁻¹ (result ⊟ prior) over the pose block [δθ, δp]: how many squared σ
  // of the prior (the LiDAR update's posterior in livo) the camera moved the pose.
  double correction_nis = 0;
  // The factor the camera's information was scaled by to keep correction_nis within
  // max_correction_nis (1: not limited); correction_nis is the limited correction's.
  double information_scale = 1;
};

class PhotometricUpdate {
 public:
  explicit PhotometricUpdate(VisualConfig config = {});

  // Refines `belief` (the prior: state and 19×19 covariance at the camera time) with `pyr`,
  // the pyramid of the current undistorted grayscale image. Visible points are chosen at the
  // prior: camera depth ≥ min_depth_m, level-0 patch inside the image, not behind another map
  // point nor the optional `depth` image (CV_32FC1, metres along camera z, ≤ 0 or NaN = none,
  // the image's size) by more than occlusion_margin_m, and a reference that warps into the
  // prior's view (area ratio in (0.25, 4), inside the stored window). The exposure is estimated
  // when estimate_exposure (its prior is the belief's); map points carry their own reference τ.
  // Writes the posterior into `belief` only when the outcome is kApplied; otherwise belief
  // is untouched. When applied, marks each tested map point as inlier/outlier of frame
  // map.frame_index() (last_update_*, last_seen_frame, consecutive_outliers).
  // Allocates only when the number of visible points grows beyond earlier calls. With a
  // rolling shutter (motion.readout_s > 0) every point is projected from the pose of the
  // row it lands on (rolling_shutter.hpp), the prior's and every iterate's. The calibration
  // is estimated as config.calibration says when estimate_calibration, otherwise held.
  VisualUpdateStats update(const ImagePyramid& pyr, const PinholeCamera& camera, VisualMap& map,
                           Belief& belief, const cv::Mat& depth = cv::Mat(),
                           const RowMotion& motion = {}, bool estimate_calibration = true);

 private:
  struct Candidate {
    int point = 0;                 // index into the map's points
    float depth = 0;               // camera z at the prior, m
    int cell = 0;                  // z-buffer cell at the prior
    std::uint32_t level_mask = 0;  // levels with a warped reference patch
    bool outlier = false;          // rejected after a level converged
    bool in_last_build = false;    // contributed to the last build()
    double mean_sq_error = 0;      // per pixel, at the last build() that used it
  };
  // The equations of every non-outlier candidate whose patch fits `level` at iterate x into
  // *eq (cleared first), its mean squared error, and Σ r² / pixel count over them (raw,
  // unweighted). Sets huber_k_ for the next build from their median RMS. Returns the number
  // of points that contributed.
  int build(const ImagePyramid& pyr, const PinholeCamera& camera, const VisualMap& map,
            const NavState& x, int level, NormalEquations* eq, double* sum_sq, int* pixels);
  // Fills cands_ with the points visible at x (see update()) and warped_ with their
  // reference patches warped into the view of x; counts into st.
  void select_visible(const ImagePyramid& pyr, const PinholeCamera& camera, const VisualMap& map,
                      const NavState& x, const cv::Mat& depth, VisualUpdateStats* st);
  // Warps the reference of map point p into the view of x (camera corrected by x, T_cw its
  // stamp's camera) at slot `slot` of warped_ (and ref_calib_jac_); sets c->level_mask.
  // False when the view is too different or the level-0 patch leaves the stored window.
  bool warp_reference(const PinholeCamera& camera, const NavState& x, const core::SE3& T_cw,
                      const VisualMapPoint& p, std::size_t slot, Candidate* c);
  // Marks candidates of the last build whose mean squared error exceeds outlier_threshold.
  int mark_outliers();
  bool estimates_calibration() const {
    const CameraCalibrationConfig& c = config_.calibration;
    return calibration_active_ &&
           (c.estimate_rotation || c.estimate_translation || c.estimate_time_offset);
  }

  VisualConfig config_;
  RowMotion motion_;                // of the update() in progress
  bool calibration_active_ = true;  // of the update() in progress
  std::vector<Candidate> cands_;
  std::vector<float> zbuf_;
  std::vector<double> rms_scratch_;
  // Per candidate and level, the reference patch warped into the current view (kPatchArea).
  std::vector<float> warped_;
  // Per candidate, A·∂u_ref/∂[δφc, δtc, δdt] (level-0 px), when the calibration is estimated.
  std::vector<Mat27> ref_calib_jac_;
  NavState warped_at_;  // the state the references were warped at
  double huber_k_ = 0;  // the pixel Huber kernel of the next build()
};

}  // namespace rmgs::frontend
