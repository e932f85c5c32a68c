#include "loop/loop_registration.hpp"

#include <algorithm>
#include <cmath>

namespace rmgs::loop {

RegistrationCloud loop_cloud(const map::Gaussians& g, const std::vector<std::size_t>& indices,
                             const LoopClosureConfig& config) {
  if (config.covariance_neighbors == 0) return cloud_from_gaussians(g, indices);
  std::vector<Eigen::Vector3d> means;
  means.reserve(indices.size());
  for (const std::size_t i : indices)
    means.push_back(g.means.at(i).cast<double>());
  CovarianceOptions cov;
  cov.k_neighbors = config.covariance_neighbors;
  return cloud_from_points(means, cov);
}

LoopRegistration register_loop(const RegistrationCloud& source, const GicpTarget& target,
                               bool coarse_first, const LoopClosureConfig& config) {
  LoopRegistration out;
  core::SE3 init;
  if (coarse_first) {  // metres off: a wide pass first
    GicpConfig coarse = config.gicp;
    coarse.max_correspondence_m =
        std::max(config.coarse_max_correspondence_m, config.gicp.max_correspondence_m);
    const GicpResult c1 = register_gaussian_gicp(source, target, core::SE3(), coarse);
    init = c1.T_target_source;
    out.coarse_iterations = c1.iterations;
  }
  out.fine = register_gaussian_gicp(source, target, init, config.gicp);
  return out;
}

const char* rejection_reason(LoopVerdict v) {
  switch (v) {
    case LoopVerdict::kNoOverlap:
      return "no overlap";
    case LoopVerdict::kNotConverged:
      return "registration did not converge";
    case LoopVerdict::kTooLittleOverlap:
      return "too little overlap";
    case LoopVerdict::kResidualTooLarge:
      return "residual too large";
    case LoopVerdict::kCorrectionTooLarge:
      return "correction larger than the drift allows";
    case LoopVerdict::kConsistent:
    case LoopVerdict::kAccepted:
      break;
  }
  return "";
}

LoopJudgement judge_loop(const GicpResult& fine, const core::SE3& T_world_current, double path_m,
                         bool cross, const LoopClosureConfig& c) {
  LoopJudgement j;
  const core::SE3 moved = fine.T_target_source * T_world_current;
  j.correction_m = (moved.translation() - T_world_current.translation()).norm();
  j.correction_deg = (moved * T_world_current.inverse()).rotation().log().norm() * 180.0 / M_PI;
  const double allowed_m =
      cross ? c.stored_candidate_radius_m
            : c.max_correction_m + c.max_correction_drift_ratio * std::abs(path_m);
  if (fine.inliers < c.gicp.min_inliers)
    j.verdict = LoopVerdict::kNoOverlap;
  else if (!fine.converged)
    j.verdict = LoopVerdict::kNotConverged;
  else if (fine.inlier_ratio < c.acceptance.min_inlier_ratio)
    j.verdict = LoopVerdict::kTooLittleOverlap;
  else if (!is_accepted(fine, c.acceptance))
    j.verdict = LoopVerdict::kResidualTooLarge;
  else if (j.correction_m > allowed_m || (!cross && j.correction_deg > c.max_correction_deg))
    j.verdict = LoopVerdict::kCorrectionTooLarge;
  else if (!cross && j.correction_m < c.min_loop_correction_m &&
           j.correction_deg < c.min_loop_correction_deg)
    j.verdict = LoopVerdict::kConsistent;
  else
    j.verdict = LoopVerdict::kAccepted;
  return j;
}

}  // namespace rmgs::loop
