// One voxel of the map: an octree of planes (VoxelMap's OctoTree, FAST-LIVO2's VoxelOctoTree).
// All positions in W, metres.
//
// Life of a node (layer 0 is the voxel, children halve the edge down to cfg.max_layer):
// - collecting: it stores points until it holds layer_init_points[layer]; then it fits a
//   plane (plane_fit.hpp). Planar (λ_min < min_eigen_value), or at max_layer → leaf;
//   otherwise it splits.
// - leaf: it keeps adding points and refits all of them every refit_every new points
//   (FAST-LIVO2's update_size_threshold_). A refit with λ_min ≥ min_eigen_value splits it
//   when below max_layer (FAST-LIVO2 instead routes later points to fresh children and drops
//   the old ones). On reaching max_points it refits once more and is frozen ("update
//   enough"): later points are ignored and its points are released, so a frozen plane costs
//   only the node.
// - seen through (free_space.hpp): a beam that crossed a leaf's plane and returned from
//   behind it is a miss, counted once per scan; a hit (any point inserted, frozen or not)
//   resets the count. A leaf with misses is in doubt and not matched; one missed in
//   clear_after_scans scans is emptied back to collecting.
// - split: its points go to the 8 children (made on demand) and are released; later points
//   are routed to the child whose octant holds them. Not a plane itself.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "frontend/lidar/plane_fit.hpp"
#include "frontend/lidar/voxel_map_config.hpp"

namespace rmgs::frontend {

// Counts of a map or subtree; bytes is an estimate of the heap and node memory it holds.
struct VoxelMapStats {
  std::size_t voxels = 0;
  std::size_t nodes = 0;         // octree nodes, roots included
  std::size_t planes = 0;        // nodes whose current plane is planar
  std::size_t frozen_nodes = 0;  // nodes that reached max_points
  std::size_t points = 0;        // points held (frozen and split nodes hold none)
  std::size_t bytes = 0;
};

class VoxelOctree {
 public:
  enum class State : unsigned char { kCollecting, kLeaf, kSplit };

  // A node whose cube is centre ± half_size (W, m) at `layer` (0 for a voxel).
  VoxelOctree(const core::Vec3& centre, double half_size, int layer);

  // Adds a world point that lies in this node's cube (not checked: a point outside goes to
  // the nearest octant). May refit, split or freeze as described above.
  void insert(const VoxelPoint& pt, const VoxelMapConfig& cfg);

  // The most probable plane of this subtree that passes match_plane() for point p (W) with
  // covariance cov_p (W) and beats best->probability; writes it to *best (with its layer)
  // and returns true, else leaves *best as it is and returns false. No allocation.
  bool match(const core::Vec3& p, const core::Mat3& cov_p, double sigma_num,
             PlaneMatch* best) const;

  // Records a miss on every plane of this subtree that the beam origin → origin + t_end·u
  // (W, u unit) sees through by margin_m (beam_sees_through), at most one per plane per
  // `scan`. Returns the misses recorded.
  int record_beam(const core::Vec3& origin, const core::Vec3& u, double t_end, double margin_m,
                  std::uint32_t scan);
  // Empties (back to collecting, no points, not frozen) the leaves with at least
  // `clear_after` misses; returns how many.
  std::size_t clear_seen_through(int clear_after);
  // No plane and no point anywhere in this subtree.
  bool holds_nothing() const;

  // Calls f(const VoxelOctree&) for this node and every descendant, parents first.
  template <class F>
  void for_each_node(F&& f) const {
    f(*this);
    if (children_)
      for (const auto& c : *children_)
        if (c) c->for_each_node(f);
  }

  // Adds this subtree's nodes, planes, frozen nodes, points and bytes to *stats; bytes counts
  // the children and the point storage, not sizeof(*this) of this node itself.
  void add_stats(VoxelMapStats* stats) const;

  State state() const { return state_; }
  int layer() const { return layer_; }
  bool frozen() const { return frozen_; }
  bool has_plane() const { return state_ == State::kLeaf && plane_.is_plane; }
  int misses() const { return misses_; }  // scans that saw this leaf through since its last hit
  const Plane& plane() const { return plane_; }
  const core::Vec3& centre() const { return centre_; }
  double half_size() const { return half_size_; }
  std::size_t num_points() const { return points_.size(); }
  // Child i (bit 0: x ≥ centre.x, bit 1: y, bit 2: z), or null.
  const VoxelOctree* child(int i) const { return children_ ? (*children_)[i].get() : nullptr; }

 private:
  int init_points(const VoxelMapConfig& cfg) const;
  void refit(const VoxelMapConfig& cfg);
  void split(const VoxelMapConfig& cfg);
  VoxelOctree& child_for(const core::Vec3& p);

  core::Vec3 centre_;
  double half_size_;
  int layer_;
  int new_points_ = 0;  // points since the last fit
  std::uint16_t misses_ = 0;
  std::uint32_t last_miss_scan_ = UINT32_MAX;
  State state_ = State::kCollecting;
  bool frozen_ = false;
  Plane plane_;
  std::vector<VoxelPoint> points_;
  std::unique_ptr<std::array<std::unique_ptr<VoxelOctree>, 8>> children_;
};

}  // namespace rmgs::frontend
