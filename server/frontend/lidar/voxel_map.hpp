// The LiDAR map of the front-end: hash-indexed voxels, each an octree of planes with
// covariances (VoxelMap, Yuan et al. 2022; FAST-LIVO2). Positions in W, metres.
//
// Use per LiDAR update: for every undistorted point, Σ_W from point_covariance.hpp, then
// match() in each IESKF iteration; after the update, update() with the points at the final
// pose and slide() with the new position. Not thread-safe for writes; concurrent const
// match() calls are safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "frontend/lidar/plane_fit.hpp"
#include "frontend/lidar/voxel_map_config.hpp"
#include "frontend/lidar/voxel_octree.hpp"

namespace rmgs::frontend {

// Integer voxel coordinates: floor(p / voxel_size) per axis.
struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const VoxelKey& o) const { return !(*this == o); }
};

// 64-bit hash of a key: the splitmix64 finaliser over the packed coordinates.
struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const noexcept;
};

class VoxelMap {
 public:
  // Throws std::invalid_argument when the config fails validate().
  explicit VoxelMap(VoxelMapConfig config = {});

  const VoxelMapConfig& config() const { return config_; }
  // The voxel holding p (W). Coordinates beyond ±2³¹ voxels are not supported.
  VoxelKey key_of(const core::Vec3& p_world) const;
  // The centre of a voxel (W).
  core::Vec3 centre_of(const VoxelKey& key) const;

  // Inserts world points with their world covariances, creating voxels as needed; each point
  // goes to its voxel's octree (refits every refit_every points, freezing at max_points).
  // Then enforces max_voxels when set.
  void update(const VoxelPoint* points, std::size_t n);
  void update(const std::vector<VoxelPoint>& points) { update(points.data(), points.size()); }
  // The same for one scan with its beams (W): when free_space.enabled, first every beam walks
  // the voxels it crosses (up to free_space.max_range_m) and records a miss on the planes it
  // sees through; then the points are inserted (a hit clears a plane's misses); then the
  // planes missed in free_space.clear_after_scans scans are emptied and voxels left with
  // nothing are erased.
  FreeSpaceStats update(const std::vector<VoxelPoint>& points,
                        const std::vector<FreeSpaceRay>& rays);

  // The best plane for point p (W) with covariance cov_p (W; measurement and pose noise):
  // among the planes of p's voxel that pass VoxelMap's test (plane_fit.hpp match_plane), the
  // one of highest probability. If none passes, the neighbouring voxel on the side of every
  // axis where p lies outside the middle half of its voxel (FAST-LIVO2's near-face rule) is
  // searched too; unlike FAST-LIVO2 this is also done when p's own voxel does not exist.
  // Returns false and leaves *out unspecified when nothing matches. No allocation.
  bool match(const core::Vec3& p_world, const core::Mat3& cov_p, PlaneMatch* out) const;

  // Records the current position (W) and, when sliding is enabled and the position moved by
  // ≥ sliding_threshold_m since the last slide (or on the first call), drops the voxels whose
  // centre is more than half_map_size_m from it along any axis. Returns how many it dropped.
  std::size_t slide(const core::Vec3& position);
  // Drops the voxels farthest (Euclidean, voxel centre) from the last slide() position until at
  // most `keep` remain. Returns how many it dropped.
  std::size_t evict_farthest(std::size_t keep);

  std::size_t num_voxels() const { return voxels_.size(); }
  // Walks the map (O(nodes)): counts and a byte estimate (octree nodes, point storage, hash
  // table nodes and buckets).
  VoxelMapStats stats() const;
  // The octree of a voxel, or null.
  const VoxelOctree* find(const VoxelKey& key) const;
  // Calls f(const VoxelKey&, const VoxelOctree& root) for every voxel (unspecified order).
  template <class F>
  void for_each_voxel(F&& f) const {
    for (const auto& [k, tree] : voxels_)
      f(k, tree);
  }
  void clear() { voxels_.clear(); }

 private:
  // Walks the voxels on one beam; appends the voxels where a plane reached the clearing count.
  std::size_t record_beam(const FreeSpaceRay& ray, std::vector<VoxelKey>* to_clear);
  bool match_in(const VoxelKey& key, const core::Vec3& p, const core::Mat3& cov_p,
                PlaneMatch* best) const;

  VoxelMapConfig config_;
  std::unordered_map<VoxelKey, VoxelOctree, VoxelKeyHash> voxels_;
  core::Vec3 position_ = core::Vec3::Zero();    // last slide() position
  core::Vec3 last_slide_ = core::Vec3::Zero();  // position of the last sliding pass
  bool slid_once_ = false;
  std::uint32_t scan_ = 0;  // update() calls with beams: misses count once per scan
  std::vector<std::pair<double, VoxelKey>> scratch_;  // evict_farthest() work space
};

}  // namespace rmgs::frontend
