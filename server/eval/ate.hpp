// Absolute trajectory error (Sturm et al., "A benchmark for the evaluation of RGB-D SLAM
// systems", IROS 2012): associate estimate stamps to ground truth, align the estimate to
// the ground truth (Umeyama), then compare positions (metres) and orientations (degrees)
// pose by pose, both in the ground-truth world frame.
#pragma once

#include <cstddef>
#include <vector>

#include "core/time.hpp"
#include "eval/alignment.hpp"
#include "eval/association.hpp"
#include "eval/error_stats.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::eval {

struct AteOptions {
  AssociationOptions association;
  AlignmentMode alignment = AlignmentMode::kSE3;
  std::size_t min_pairs = 3;  // fewer associated pairs is an error
};

struct TimeRange {
  std::size_t poses = 0;
  core::TimeNs first = 0, last = 0;  // 0, 0 when empty
};

struct AteResult {
  AteOptions options;
  TimeRange gt_range, est_range;  // of the whole inputs
  AlignmentResult alignment;      // S_gt_est, identity for kNone
  // Associated pairs with the estimate already aligned (T_world_est in the gt world).
  std::vector<PosePair> pairs;
  std::vector<double> translation_errors_m;  // |t_gt - t_est| per pair
  std::vector<double> rotation_errors_deg;   // angle of R_gtᵀ R_est per pair
  ErrorStats translation_m;
  ErrorStats rotation_deg;

  // Seconds from the first to the last pair.
  double duration_s() const;
};

// Throws core::InputError when fewer than options.min_pairs pairs associate (the message
// gives the count, max-dt and the time ranges of both inputs) or the alignment is
// degenerate (see umeyama_alignment).
AteResult compute_ate(const storage::TumTrajectory& gt, const storage::TumTrajectory& est,
                      const AteOptions& options = {});

// Angle of the rotation between a and b (geodesic distance), degrees in [0, 180].
double rotation_angle_deg(const core::SO3& a, const core::SO3& b);

}  // namespace rmgs::eval
