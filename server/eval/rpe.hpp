// Relative pose error over a fixed travelled distance (KITTI odometry style): drift per
// metre, independent of where along the trajectory an error happened.
#pragma once

#include <vector>

#include "eval/association.hpp"
#include "eval/error_stats.hpp"

namespace rmgs::eval {

struct RpeResult {
  double delta_m = 0;             // the segment length asked for
  ErrorStats translation_pct;     // |translation error| / segment length * 100
  ErrorStats rotation_deg_per_m;  // rotation error angle / segment length
};

// For every pair i, the first pair j after it whose ground-truth path length from i is at
// least delta_m (path length summed over the pairs' gt positions) gives one segment of
// length L: E = (G_i⁻¹ G_j)⁻¹ (E_i⁻¹ E_j), error |t(E)| / L and angle(E) / L. `pairs` as
// AteResult::pairs (estimate aligned, so a sim3 scale is applied). No segments (all stats
// count 0) when the trajectory is shorter than delta_m. Throws std::invalid_argument
// unless delta_m > 0.
RpeResult compute_rpe(const std::vector<PosePair>& pairs, double delta_m);

}  // namespace rmgs::eval
