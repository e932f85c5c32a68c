// Voxel-PCA geometric priors (PAPER.md Sec. III-A): a coloured world cloud is cut into
// hash-indexed octree voxels; each leaf voxel gets a PCA, a planar / linear / unreliable
// class, the descriptor g = [v_k; μ] with its covariance Σg, and a reliability flag that
// every point of the voxel inherits with the voxel's rotation and log-scales. Everything is
// in W: positions in m, covariances of positions in m², of unit directions in (unit)².
//
// Σg. With C = (1/N) Σ (p_i − μ)(p_i − μ)ᵀ = V Λ Vᵀ, first-order eigenvector perturbation
// gives ∂v_k/∂p_i = V F_i, row m of F_i being (p_i − μ)ᵀ (v_m v_kᵀ + v_k v_mᵀ) / (N (λ_k − λ_m))
// for m ≠ k and 0 for m = k; ∂μ/∂p_i = I/N. With J_i = [V F_i; I/N] (6×3),
// Σg = Σ_i J_i Σ_i J_iᵀ (k = min for planes, k = max for lines).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "core/config_node.hpp"
#include "map/world_point.hpp"

namespace rmgs::mapping {

struct VoxelPcaConfig {
  double voxel_size_m = 0.5;  // root voxel edge: FAST-LIVO2 / VoxelMap default (frontend.yaml)
  int max_depth = 2;          // octree levels below the root: FAST-LIVO2 max_layer (frontend.yaml)
  int min_points = 5;         // PCA and subdivision need this many: FAST-LIVO2 layer_init_points
  double tau_p_m2 = 0.0025;  // planar if λ_min < τp: FAST-LIVO2 min_eigen_value (paper gives none)
  double tau_l = 10.0;  // linear if λ_max/λ_min > τl: chosen, length std > ~3.2× thickness std
  double reliability_max_trace = 0.01;  // reliable if tr(Σg[0:3,0:3]) < this: chosen, ~(0.1 rad)²
  double eigen_floor_m2 = 1e-6;  // s_pca floor on λ: chosen, (1 mm)², below any LiDAR's noise
};

// Reads the keys above (all optional, each range-checked) and rejects unknown keys.
// Throws core::ConfigError.
VoxelPcaConfig parse_voxel_pca_config(const core::ConfigNode& node);

enum class VoxelClass : uint8_t { kUnreliable = 0, kPlanar = 1, kLinear = 2 };

// One leaf voxel of the octree.
struct VoxelRecord {
  Eigen::Vector3i root_key = Eigen::Vector3i::Zero();  // floor(p / voxel_size_m) of the root
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();    // centre of this (sub)voxel, W, m
  double size_m = 0;                                   // edge length of this (sub)voxel
  int depth = 0;                                       // 0 = root voxel
  int num_points = 0;
  bool has_pca = false;  // num_points >= min_points; otherwise only mu is set
  VoxelClass cls = VoxelClass::kUnreliable;
  Eigen::Vector3d mu = Eigen::Vector3d::Zero();           // mean, W
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();          // C (1/N normalisation), m²
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // λ_min ≤ λ_mid ≤ λ_max, m²
  Eigen::Matrix3d eigenvectors =
      Eigen::Matrix3d::Identity();  // columns v_min, v_mid, v_max, det +1
  // g = [v_k; μ] (v_k = v_min planar, v_max linear; sign as in `eigenvectors`) and Σg. For an
  // unreliable class both stay zero; a degenerate gap (λ_k = λ_m) puts +inf on the direction
  // diagonal.
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> sigma_g = Eigen::Matrix<double, 6, 6>::Zero();
  double direction_trace = 0;  // tr of Σg's direction block (inf when degenerate)
  bool reliable = false;       // planar or linear, and direction_trace < reliability_max_trace
};

// The prior attached to one input point (the paper's (p, R_pca, s_pca, colour, m)).
struct PointPrior {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // the input position, W
  // Rotation body→W whose columns are v_min, v_mid, v_max (a proper rotation), as w, x, y, z;
  // identity when the voxel has no PCA.
  Eigen::Vector4d rotation_wxyz = Eigen::Vector4d(1, 0, 0, 0);
  // log(sqrt(max(λ, eigen_floor))) for λ_min, λ_mid, λ_max (axis order of the rotation);
  // all log(sqrt(eigen_floor)) when the voxel has no PCA. log metres.
  Eigen::Vector3d log_scale = Eigen::Vector3d::Zero();
  std::array<uint8_t, 3> rgb{{0, 0, 0}};
  bool colored = false;
  uint8_t m = 0;   // 1: the voxel's descriptor is reliable
  int voxel = -1;  // index into VoxelPcaResult::voxels
};

struct VoxelPcaResult {
  std::vector<PointPrior> points;   // one per input point, in input order
  std::vector<VoxelRecord> voxels;  // leaf voxels, in no particular order
  int planar_voxels = 0, linear_voxels = 0, unreliable_voxels = 0;
  std::size_t planar_points = 0, linear_points = 0, unreliable_points = 0;  // by voxel class
  std::size_t reliable_points = 0;                                          // m = 1
};

// Voxel-PCA over `cloud` (W). A root voxel is split into 8 children, recursively up to
// max_depth, while it has at least min_points and is neither planar nor linear. Classification
// follows the paper (planar if λ_min < τp, else linear if λ_max/λ_min > τl) with one addition:
// a voxel passing both tests whose λ_mid is nearer λ_min than λ_max (λ_mid² < λ_min λ_max, a
// thin line whose "normal" is undefined) is linear, not planar. Non-finite points are kept in
// order but get no voxel (voxel = -1, m = 0). Deterministic; single-threaded.
VoxelPcaResult compute_voxel_pca(const std::vector<map::WorldPoint>& cloud,
                                 const VoxelPcaConfig& config);
// The same into `out`, reusing its buffers' capacity (no allocation once warm, apart from
// the root-voxel hash table).
void compute_voxel_pca(const std::vector<map::WorldPoint>& cloud, const VoxelPcaConfig& config,
                       VoxelPcaResult* out);

}  // namespace rmgs::mapping
