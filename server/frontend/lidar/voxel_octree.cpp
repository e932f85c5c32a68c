#include "frontend/lidar/voxel_octree.hpp"

#include <algorithm>

#include "frontend/lidar/free_space.hpp"

namespace rmgs::frontend {

VoxelOctree::VoxelOctree(const core::Vec3& centre, double half_size, int layer)
    : centre_(centre), half_size_(half_size), layer_(layer) {}

int VoxelOctree::init_points(const VoxelMapConfig& cfg) const {
  const auto& v = cfg.layer_init_points;
  return v[std::min<std::size_t>(static_cast<std::size_t>(layer_), v.size() - 1)];
}

void VoxelOctree::insert(const VoxelPoint& pt, const VoxelMapConfig& cfg) {
  if (state_ != State::kSplit) misses_ = 0;  // hit: the surface is still there
  switch (state_) {
    case State::kSplit:
      child_for(pt.p).insert(pt, cfg);
      return;
    case State::kCollecting:
      points_.push_back(pt);
      if (static_cast<int>(points_.size()) >= init_points(cfg)) {
        state_ = State::kLeaf;
        refit(cfg);
      }
      break;
    case State::kLeaf:
      if (frozen_) return;
      points_.push_back(pt);
      if (++new_points_ >= cfg.refit_every || static_cast<int>(points_.size()) >= cfg.max_points)
        refit(cfg);
      break;
  }
  if (state_ == State::kLeaf && static_cast<int>(points_.size()) >= cfg.max_points) {
    frozen_ = true;
    std::vector<VoxelPoint>().swap(points_);
  }
}

void VoxelOctree::refit(const VoxelMapConfig& cfg) {
  fit_plane(points_.data(), points_.size(), cfg.min_eigen_value, &plane_);
  new_points_ = 0;
  // Split on a spread of points (λ_min over the threshold), not on a degenerate fit (points
  // on a line so far: λ_min ≈ λ_mid), which keeps collecting as a leaf without a plane.
  if (!plane_.is_plane && plane_.min_eigen >= cfg.min_eigen_value && layer_ < cfg.max_layer)
    split(cfg);
}

void VoxelOctree::split(const VoxelMapConfig& cfg) {
  state_ = State::kSplit;
  if (!children_) children_ = std::make_unique<std::array<std::unique_ptr<VoxelOctree>, 8>>();
  std::vector<VoxelPoint> pts;
  pts.swap(points_);
  for (const VoxelPoint& pt : pts)
    child_for(pt.p).insert(pt, cfg);
}

VoxelOctree& VoxelOctree::child_for(const core::Vec3& p) {
  const int ix = p.x() >= centre_.x(), iy = p.y() >= centre_.y(), iz = p.z() >= centre_.z();
  auto& slot = (*children_)[ix | (iy << 1) | (iz << 2)];
  if (!slot) {
    const double h = 0.5 * half_size_;
    const core::Vec3 c = centre_ + core::Vec3(ix ? h : -h, iy ? h : -h, iz ? h : -h);
    slot = std::make_unique<VoxelOctree>(c, h, layer_ + 1);
  }
  return *slot;
}

bool VoxelOctree::match(const core::Vec3& p, const core::Mat3& cov_p, double sigma_num,
                        PlaneMatch* best) const {
  if (state_ == State::kSplit) {
    bool found = false;
    for (const auto& c : *children_)
      if (c && c->match(p, cov_p, sigma_num, best)) found = true;
    return found;
  }
  // A plane seen through since its last hit is in doubt: its object may have moved on.
  if (!has_plane() || misses_ > 0 ||
      !match_plane(plane_, p, cov_p, sigma_num, best->probability, best))
    return false;
  best->layer = layer_;
  return true;
}

int VoxelOctree::record_beam(const core::Vec3& origin, const core::Vec3& u, double t_end,
                             double margin_m, std::uint32_t scan) {
  if (state_ == State::kSplit) {
    int n = 0;
    for (const auto& c : *children_)
      if (c) n += c->record_beam(origin, u, t_end, margin_m, scan);
    return n;
  }
  if (!has_plane() || last_miss_scan_ == scan ||
      !beam_sees_through(plane_, centre_, half_size_, origin, u, t_end, margin_m))
    return 0;
  last_miss_scan_ = scan;
  if (misses_ < UINT16_MAX) ++misses_;
  return 1;
}

std::size_t VoxelOctree::clear_seen_through(int clear_after) {
  if (state_ == State::kSplit) {
    std::size_t n = 0;
    for (const auto& c : *children_)
      if (c) n += c->clear_seen_through(clear_after);
    return n;
  }
  if (misses_ < clear_after) return 0;
  state_ = State::kCollecting;
  frozen_ = false;
  new_points_ = 0;
  misses_ = 0;
  plane_ = Plane();
  std::vector<VoxelPoint>().swap(points_);
  return 1;
}

bool VoxelOctree::holds_nothing() const {
  if (state_ == State::kSplit) {
    for (const auto& c : *children_)
      if (c && !c->holds_nothing()) return false;
    return true;
  }
  return !has_plane() && points_.empty();
}

void VoxelOctree::add_stats(VoxelMapStats* s) const {
  ++s->nodes;
  if (has_plane()) ++s->planes;
  if (frozen_) ++s->frozen_nodes;
  s->points += points_.size();
  s->bytes += points_.capacity() * sizeof(VoxelPoint);
  if (!children_) return;
  s->bytes += sizeof(*children_);
  for (const auto& c : *children_) {
    if (!c) continue;
    s->bytes += sizeof(VoxelOctree);
    c->add_stats(s);
  }
}

}  // namespace rmgs::frontend
