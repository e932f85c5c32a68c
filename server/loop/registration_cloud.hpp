// The input of Gaussian-GICP (PAPER.md Sec. III-D): a cloud of 3D Gaussians given by their
// means (metres) and covariances (m²), all in one frame (the frame of the cloud: "source" or
// "target" of a registration). Built from map Gaussians (the loop-closure source and target
// sets) or from raw points, whose covariances come from their k nearest neighbours (GICP).
//
// Covariance regularization (on by default, as in the paper and in Segal et al., "Generalized-
// ICP", RSS 2009, the plane-to-plane model): Σ = V diag(1, 1, 1e-3) Vᵀ, where V are Σ's
// eigenvectors and 1e-3 goes to the axis of the SMALLEST eigenvalue (the surface normal). The
// values are absolute (m²), not scaled by the original eigenvalues: every element is then a
// thin disc whose only information is its plane, which makes the cost a plane-to-plane
// distance that is insensitive to sampling density and to splat size.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "map/gaussians.hpp"

namespace rmgs::loop {

struct RegistrationCloud {
  std::vector<Eigen::Vector3d> means;        // metres, in the cloud's frame
  std::vector<Eigen::Matrix3d> covariances;  // m², symmetric positive definite

  std::size_t size() const { return means.size(); }
  bool empty() const { return means.empty(); }
  // Throws std::invalid_argument("<what>: ...") when empty, when the two arrays differ in
  // length, or on a non-finite mean or covariance entry (index named).
  void check_valid(const char* what) const;
};

// The plane-to-plane eigenvalues of the regularization (Segal et al.): in-plane, normal.
constexpr double kPlaneEigenvalue = 1.0;    // m²
constexpr double kNormalEigenvalue = 1e-3;  // m²

// rmgs-register's thinning of raw point clouds (metres; its --voxel default): with k = 10
// the best of 0.05-0.25 m on the real pair (rmgs-bench-register).
constexpr double kScanVoxelM = 0.1;

struct CovarianceOptions {
  // Replace eigenvalues by (1, 1, 1e-3) m² (see the top of this file). Off: the covariances
  // are kept, only floored at min_eigenvalue_m2 so that Σ_tar + R Σ_src Rᵀ is invertible.
  bool regularize = true;
  double min_eigenvalue_m2 = 1e-6;  // used when !regularize: (1 mm)²
  // cloud_from_points only. 10, not GICP's (and PCL's) customary 20: on the real small_gicp
  // pair at 0.1 m voxels k = 10 lands 0.0012° from the reference and k = 20 0.42° (PCL's
  // GICP alike), and on recorded simulated loop trials 10 and 20 tie (rmgs-bench-register,
  // rmgs-bench-loop-register; docs/benchmarks.md).
  int k_neighbors = 10;
  // Throws std::invalid_argument naming the field: k_neighbors < 3, min_eigenvalue_m2 <= 0
  // or not finite.
  void validate() const;
};

// Σ with its eigenvalues replaced by (1, 1, 1e-3) m², the smallest getting 1e-3.
Eigen::Matrix3d regularize_plane(const Eigen::Matrix3d& covariance);
// Σ with eigenvalues below `min_eigenvalue` raised to it.
Eigen::Matrix3d floor_eigenvalues(const Eigen::Matrix3d& covariance, double min_eigenvalue);

// One element per Gaussian, in the Gaussians' frame: mean, Σ = R diag(exp(2·log_scale)) Rᵀ
// with R from the (normalized) w,x,y,z quaternion, then regularized or floored per `options`
// (k_neighbors is unused). Throws std::invalid_argument for an empty or inconsistent set, a
// non-finite value or a zero quaternion (index named).
RegistrationCloud cloud_from_gaussians(const map::Gaussians& gaussians,
                                       const CovarianceOptions& options = {});
// The same for gaussians[indices[0]], gaussians[indices[1]], ...; an index out of range or
// an empty `indices` is std::invalid_argument.
RegistrationCloud cloud_from_gaussians(const map::Gaussians& gaussians,
                                       const std::vector<std::size_t>& indices,
                                       const CovarianceOptions& options = {});

// One element per point: the point itself as mean, the sample covariance of its
// min(k_neighbors, size) nearest neighbours (itself included) as Σ, then regularized or
// floored. Multi-threaded (TBB). Throws std::invalid_argument for fewer than 3 points or a
// non-finite coordinate (index named).
RegistrationCloud cloud_from_points(const std::vector<Eigen::Vector3d>& points,
                                    const CovarianceOptions& options = {});

// The centroid of the points in each cubic voxel of edge `voxel_m` (metres, > 0, else
// std::invalid_argument), voxels in order of first appearance (deterministic). Points with a
// non-finite coordinate are dropped.
std::vector<Eigen::Vector3d> voxel_downsample(const std::vector<Eigen::Vector3d>& points,
                                              double voxel_m);

// The index of the first point of each voxel (edge voxel_m > 0, else std::invalid_argument),
// in increasing order; non-finite points are skipped. For thinning Gaussians, whose shapes
// an average would blur: cloud_from_gaussians(g, voxel_representatives(means, v)).
std::vector<std::size_t> voxel_representatives(const std::vector<Eigen::Vector3d>& points,
                                               double voxel_m);

}  // namespace rmgs::loop
