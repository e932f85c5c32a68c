// The reference implementation: PCL's pcl::GeneralizedIterativeClosestPoint on raw points
// (its own k-nearest-neighbour covariances, regularized to (1, 1, 1e-3) as in Segal et al.,
// and its BFGS inner optimizer), with the settings of a GicpConfig mapped onto PCL's.
// Used by rmgs-register --method gicp and by rmgs-bench-register, to compare against ours.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/se3.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/registration_cloud.hpp"

namespace rmgs::loop {

// T_target_source (maps source points into the target frame) from PCL's GICP, started at
// the initial guess. Mapped settings: max_correspondence_m → setMaxCorrespondenceDistance,
// max_iterations → setMaximumIterations, rotation_eps_rad → setRotationEpsilon,
// translation_eps_m → setTransformationEpsilon, k_neighbors → setCorrespondenceRandomness.
// The result's converged / iterations / seconds are PCL's (seconds: setInput* and align,
// i.e. its covariances and k-d trees included); cost, RMSE, inliers and information are
// evaluate_alignment() of the final T on cloud_from_points() of the same points (our
// regularized covariances, computed after the timed part, so both methods are scored alike). PCL's
// warnings are silenced (its console verbosity is set to errors only, process-wide). Throws
// std::invalid_argument for fewer than 3 points, non-finite values or a bad config.
GicpResult register_pcl_gicp(const std::vector<Eigen::Vector3d>& source_points,
                             const std::vector<Eigen::Vector3d>& target_points,
                             const core::SE3& initial_T_target_source, const GicpConfig& config,
                             int k_neighbors = CovarianceOptions{}.k_neighbors);

}  // namespace rmgs::loop
