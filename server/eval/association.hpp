// Time association of an estimated trajectory to ground truth: one (gt, est) pose pair per
// estimate stamp that can be matched.
#pragma once

#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::eval {

enum class AssociationMethod {
  // Ground truth linearly interpolated (translation) and SLERPed (rotation) between the two
  // samples bracketing the estimate stamp; both must lie within max_dt of it. The default:
  // with dense ground truth (the simulator's 200 Hz against a 10 Hz estimate) it removes
  // the up-to-half-period timing error that nearest matching leaves. No extrapolation:
  // estimates before the first or after the last gt stamp are not paired.
  kInterpolate,
  // The nearest ground-truth sample within max_dt (ties go to the earlier one). A gt
  // sample may serve several estimates when the estimate is the denser stream.
  kNearest,
};

struct AssociationOptions {
  AssociationMethod method = AssociationMethod::kInterpolate;
  core::TimeNs max_dt = 20'000'000;  // 0.02 s, the tolerance of TUM's associate.py
};

struct PosePair {
  core::TimeNs stamp = 0;  // the estimate's stamp
  core::SE3 T_world_gt;    // ground truth at `stamp` (interpolated or nearest)
  core::SE3 T_world_est;   // the estimate, unchanged
};

// Pairs in increasing stamp order; estimate stamps that cannot be matched are skipped.
// Both inputs must be sorted by strictly increasing stamp (as read_tum_trajectory gives).
std::vector<PosePair> associate(const storage::TumTrajectory& gt, const storage::TumTrajectory& est,
                                const AssociationOptions& options = {});

// Pose at fraction a in [0, 1] from A (a = 0) to B (a = 1): lerp of translation, SLERP of
// rotation.
core::SE3 interpolate_pose(const core::SE3& A, const core::SE3& B, double a);

}  // namespace rmgs::eval
