// Plane fitting to points with covariances and the plane's 6×6 (normal, centre) covariance
// (VoxelMap, Yuan et al. 2022; FAST-LIVO2), plus the point-to-plane association test used by
// the LiDAR update. Everything is in W (metres, m²) unless said otherwise.
//
// Fit. For points p_i (i = 1..N) with centroid q = (1/N) Σ p_i and scatter
// C = (1/N) Σ (p_i − q)(p_i − q)ᵀ = V Λ Vᵀ (λ_1 ≤ λ_2 ≤ λ_3, columns v_m), the normal is the
// eigenvector of the smallest eigenvalue, n = v_1 (k = 1), and d = −nᵀq so nᵀx + d = 0 on it.
//
// Covariance. By first-order eigenvector perturbation, ∂v_k = Σ_{m≠k} v_m v_mᵀ ∂C v_k /
// (λ_k − λ_m); with ∂C/∂p_i^j = (1/N)(e_j (p_i − q)ᵀ + (p_i − q) e_jᵀ) (the terms through q
// vanish because Σ (p_i − q) = 0) this gives ∂n/∂p_i = V F_i, where row m of F_i is
//   (p_i − q)ᵀ (v_k v_mᵀ + v_m v_kᵀ) / (N (λ_k − λ_m))   for m ≠ k, and 0 for m = k;
// and ∂q/∂p_i = I/N. With J_i = [V F_i; I/N] (6×3), Σ_[n;q] = Σ_i J_i Σ_i J_iᵀ.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "core/se3.hpp"
#include "core/so3.hpp"

namespace rmgs::frontend {

// A world point and its world covariance (measurement noise and pose uncertainty).
struct VoxelPoint {
  core::Vec3 p = core::Vec3::Zero();    // W, m
  core::Mat3 cov = core::Mat3::Zero();  // W, m²
};

struct Plane {
  core::Vec3 normal = core::Vec3::UnitZ();  // unit, smallest-eigenvalue direction (sign free)
  core::Vec3 centre = core::Vec3::Zero();   // centroid of the points, W
  core::Mat6 cov = core::Mat6::Zero();      // covariance of [normal; centre]
  double d = 0;                             // offset: nᵀx + d = 0 on the plane
  double radius = 0;                        // sqrt(λ_max), m: the plane's extent
  double min_eigen = 0, mid_eigen = 0, max_eigen = 0;  // λ_1 ≤ λ_2 ≤ λ_3 of C, m²
  int num_points = 0;                                  // points of the last fit
  bool is_plane = false;  // λ_min < threshold (and a well-defined normal)
};

// Fits `out` to pts[0..n). `is_plane` is λ_min < min_eigen_threshold and λ_2 − λ_1 > 1e-12
// (else the normal is undefined and its covariance unbounded). Fewer than 3 points: not a
// plane (only the centre is set). No allocation.
void fit_plane(const VoxelPoint* pts, std::size_t n, double min_eigen_threshold, Plane* out);

// The association of a world point to a plane, for the LiDAR update (FAST-LIVO2's ptpl): the
// residual r = nᵀp + d and its variance. The IESKF row is H = nᵀ [−R_WI [p_I]×, I, 0 ...]
// (nᵀ world_point_pose_jacobian(), point_covariance.hpp) with weight 1 / (sigma_l + eps)
// (PAPER.md). sigma_l uses the covariance given to the test (in VoxelMap the world covariance
// with pose noise); FAST-LIVO2 weights with the measurement part only, i.e.
// 1 / (0.001 + sigma_plane + nᵀ R Σ_I Rᵀ n), which sigma_plane allows computing.
struct PlaneMatch {
  core::Vec3 normal = core::Vec3::UnitZ();  // W, unit
  core::Vec3 centre = core::Vec3::Zero();   // W
  double d = 0;                             // nᵀx + d = 0
  double residual = 0;                      // signed point-to-plane distance nᵀp + d, m
  double sigma_plane = 0;  // J Σ_plane Jᵀ with J = [(p − q)ᵀ, −nᵀ]: plane part of Var(r), m²
  double sigma_l = 0;      // sigma_plane + nᵀ Σ_p n: the total Var(r) used by the test, m²
  double probability = 0;  // exp(−r²/(2 sigma_l)) / sqrt(sigma_l): the selection score
  core::Mat6 plane_cov = core::Mat6::Zero();  // Σ of [normal; centre]
  int layer = 0;                              // octree layer of the plane
};

// VoxelMap's test of point p (W) with covariance cov_p (W) against a plane: requires the
// point's in-plane distance from the centre ≤ 3·radius and |r| < sigma_num·sqrt(sigma_l).
// When it passes with probability > min_probability, fills `out` (layer left as is) and
// returns true; otherwise leaves `out` untouched. No allocation.
bool match_plane(const Plane& plane, const core::Vec3& p, const core::Mat3& cov_p, double sigma_num,
                 double min_probability, PlaneMatch* out);

}  // namespace rmgs::frontend
