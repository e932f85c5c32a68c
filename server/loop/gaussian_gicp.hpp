// Gaussian-GICP (PAPER.md Sec. III-D): the rigid transform T_target_source (maps source
// points into the target frame) that minimizes
//     Σ_m  r_mᵀ Σ_m⁻¹ r_m,   r_m = μ_n^tar − T μ_m^src,   Σ_m = Σ_n^tar + R Σ_m^src Rᵀ,
// over the source elements m whose nearest target mean n (after applying T) lies within
// max_correspondence_m. Correspondences are found again every iteration (k-d tree on the
// target means); each iteration is a Levenberg-Marquardt step on SE(3) with the right
// perturbation of core/se3.hpp, T ← T · Exp(ξ), ξ = [ρ; φ] (metres; radians), with
// Σ_m⁻¹ computed once per iteration at the current T and held fixed for its trial steps
// (as in Segal et al. and PCL). H and b are accumulated in parallel (TBB, deterministic
// reduction: the same input gives the same output).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>

#include "core/se3.hpp"
#include "loop/registration_cloud.hpp"

namespace rmgs::loop {

namespace detail {
class PointIndex;
}

struct GicpConfig {
  // Source-target pairs farther apart than this (metres, after applying T) are outliers.
  // 1 m: small_gicp's default; loop candidates come with an odometry guess within that.
  double max_correspondence_m = 1.0;
  int max_iterations = 64;  // outer iterations (each re-finds the correspondences)
  // Converged when an accepted step has |φ| < rotation_eps_rad and |ρ| < translation_eps_m:
  // 1e-4 rad (0.006°) and 0.1 mm, well below the 0.05° / 2 cm the loop edges need.
  double rotation_eps_rad = 1e-4;
  double translation_eps_m = 1e-4;
  // Levenberg-Marquardt: the damping λ of (H + λI) ξ = −b starts here, is divided by 10 on
  // an accepted step and multiplied by 10 (up to max_lm_tries times) on a rejected one.
  double initial_lambda = 1e-4;
  int max_lm_tries = 10;
  // Huber kernel on the Mahalanobis distance sqrt(rᵀΣ⁻¹r) (dimensionless); 0: plain least
  // squares (the paper's cost). With the default regularization a value of 1 cuts pairs
  // more than ~4.5 cm off their planes.
  double huber_delta = 0.0;
  // Fewer inliers than this and the estimate is under-determined: stop, not converged.
  std::size_t min_inliers = 10;
  // Throws std::invalid_argument naming the field that is out of range or not finite.
  void validate() const;
};

struct GicpResult {
  core::SE3 T_target_source;  // maps source points into the target frame
  bool converged = false;     // an update fell below the epsilons within max_iterations
  int iterations = 0;         // outer iterations run
  // At the final T and its correspondences:
  double cost = 0;                 // Σ rᵀΣ⁻¹r (Huber-weighted when huber_delta > 0)
  double mean_mahalanobis_sq = 0;  // cost / inliers (dimensionless)
  double rmse_m = 0;               // sqrt(mean |r|²) over inliers: point-to-point, metres
  std::size_t inliers = 0;         // source elements with a correspondence
  double inlier_ratio = 0;         // inliers / source size
  // H = Σ Jᵀ Σ⁻¹ J at the final T, in the se3.hpp tangent ξ = [ρ; φ] of the right
  // perturbation T_true = T_target_source · Exp(ξ): the information of the estimate under
  // the model's covariances. With the (1, 1, 1e-3) m² regularization those are a modelling
  // choice, not measured noise, so a pose graph should scale H (or use it only as a shape).
  core::Mat6 information = core::Mat6::Zero();
  double seconds = 0;  // wall time of the call (k-d tree build included)
};

// A target cloud with its k-d tree built once, to register several sources against it.
class GicpTarget {
 public:
  // Throws std::invalid_argument when `cloud` is not valid (RegistrationCloud::check_valid).
  explicit GicpTarget(RegistrationCloud cloud);
  ~GicpTarget();
  GicpTarget(GicpTarget&&) noexcept;
  GicpTarget& operator=(GicpTarget&&) noexcept;

  const RegistrationCloud& cloud() const;
  // Internal: the k-d tree over the target means.
  const detail::PointIndex& index() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Registers `source` onto `target` from the initial guess. Throws std::invalid_argument
// for an invalid source (empty, non-finite), a non-finite initial guess or a bad config.
// Non-convergence is not an error: see GicpResult::converged and is_accepted().
GicpResult register_gaussian_gicp(const RegistrationCloud& source, const GicpTarget& target,
                                  const core::SE3& initial_T_target_source = {},
                                  const GicpConfig& config = {});
GicpResult register_gaussian_gicp(const RegistrationCloud& source, const RegistrationCloud& target,
                                  const core::SE3& initial_T_target_source = {},
                                  const GicpConfig& config = {});

// The statistics of a given T (no optimization): cost, RMSE, inliers and the information
// matrix as in GicpResult; converged = false, iterations = 0. Used to score another
// method's estimate (PCL's GICP) on the same terms.
GicpResult evaluate_alignment(const RegistrationCloud& source, const GicpTarget& target,
                              const core::SE3& T_target_source, const GicpConfig& config = {});

struct AcceptanceConfig {
  // At least this fraction of the source has a correspondence: the loop's source segment
  // lies inside the target set by construction, so half of it overlapping is a low bar.
  double min_inlier_ratio = 0.5;
  // Point-to-point RMSE (metres) of the inliers. It includes the in-plane offsets of
  // differently sampled surfaces and every pair up to max_correspondence_m, so a correct
  // alignment is not near 0. 0.25 (was 0.2) from rmgs-bench-loop-register on 300 recorded
  // simulated loop trials: 196 pass instead of 106, all within 0.043 m / 0.10° of the
  // truth (0.041 m / 0.07° at 0.2); 0.3 passes 242 (within 0.044 m) but also the wrong
  // local fit of test_loop_closer's shifted facade (0.23 m off at 0.285 m RMSE). The real
  // small_gicp pair's correct alignment measures 0.20 m at 0.1 m voxels, which 0.2 refused.
  double max_rmse_m = 0.25;
  // Throws std::invalid_argument naming the field out of range.
  void validate() const;
};

// converged && inlier_ratio >= min_inlier_ratio && rmse_m <= max_rmse_m.
bool is_accepted(const GicpResult& result, const AcceptanceConfig& acceptance = {});

}  // namespace rmgs::loop
