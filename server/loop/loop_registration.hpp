// One loop candidate's registration and its verdict, as LoopCloser runs them (and as
// rmgs-bench-loop-register runs them again on recorded trials with other settings): the
// coarse pass for a session not yet aligned to a stored map, the fine pass, then the gates
// (overlap, convergence, fit, the correction's size against the drift the odometry can have).
#pragma once

#include <cstddef>
#include <vector>

#include "core/se3.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/loop_closure_config.hpp"
#include "loop/registration_cloud.hpp"
#include "map/gaussians.hpp"

namespace rmgs::loop {

// The registration cloud of g[indices] (already thinned): the Gaussians' own covariances,
// or their means' with covariances from covariance_neighbors neighbours (the config's).
RegistrationCloud loop_cloud(const map::Gaussians& g, const std::vector<std::size_t>& indices,
                             const LoopClosureConfig& config);

struct LoopRegistration {
  GicpResult fine;  // its T_target_source is the world ← world correction C
  int coarse_iterations = 0;
};

// From the identity (the two sets are in one world frame); with coarse_first, a pass with
// coarse_max_correspondence_m first (a session metres off a stored map).
LoopRegistration register_loop(const RegistrationCloud& source, const GicpTarget& target,
                               bool coarse_first, const LoopClosureConfig& config);

enum class LoopVerdict {
  kNoOverlap,           // fewer inliers than GicpConfig::min_inliers
  kNotConverged,        //
  kTooLittleOverlap,    // inlier ratio below AcceptanceConfig::min_inlier_ratio
  kResidualTooLarge,    // RMSE above AcceptanceConfig::max_rmse_m
  kCorrectionTooLarge,  // moves the segment more than the drift allows
  kConsistent,          // within the session, below min_loop_correction_*: not applied
  kAccepted,
};

// The statistics' reason for a rejected verdict ("no overlap", ...); "" for the others.
const char* rejection_reason(LoopVerdict v);

struct LoopJudgement {
  LoopVerdict verdict = LoopVerdict::kNoOverlap;
  double correction_m = 0, correction_deg = 0;  // how far C moves the current loopframe
};

// The verdict on `fine` for the current loopframe at T_world_current, path_m of odometry
// after the candidate; `cross`: against a stored map not yet aligned (the correction may
// then be as large as stored_candidate_radius_m, and is never merely consistent).
LoopJudgement judge_loop(const GicpResult& fine, const core::SE3& T_world_current, double path_m,
                         bool cross, const LoopClosureConfig& config);

}  // namespace rmgs::loop
