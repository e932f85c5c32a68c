#include "loop/loop_candidates.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace rmgs::loop {

struct LoopCandidates::Tree {
  pcl::KdTreeFLANN<pcl::PointXYZ> kdtree;
};

void CandidateQuery::validate() const {
  if (!std::isfinite(radius_m) || radius_m <= 0.0)
    throw std::invalid_argument("CandidateQuery.radius_m must be finite and > 0");
  if (!std::isfinite(min_time_gap_s) || min_time_gap_s < 0.0)
    throw std::invalid_argument("CandidateQuery.min_time_gap_s must be finite and >= 0");
}

LoopCandidates::LoopCandidates() = default;
LoopCandidates::~LoopCandidates() = default;
LoopCandidates::LoopCandidates(LoopCandidates&&) noexcept = default;
LoopCandidates& LoopCandidates::operator=(LoopCandidates&&) noexcept = default;

void LoopCandidates::add(const Loopframe& loopframe) {
  const std::string what = "LoopCandidates::add: loopframe " + std::to_string(loopframe.id);
  if (slot_of_id_.count(loopframe.id)) throw std::invalid_argument(what + " was already added");
  if (!loopframe.position_world.allFinite())
    throw std::invalid_argument(what + " has a non-finite position");
  if (!loopframe.stored) {
    if (have_live_ && loopframe.index <= last_live_index_)
      throw std::invalid_argument(what + ": index " + std::to_string(loopframe.index) +
                                  " does not follow the previous live index " +
                                  std::to_string(last_live_index_));
    have_live_ = true;
    last_live_index_ = loopframe.index;
  }
  slot_of_id_.emplace(loopframe.id, entries_.size());
  entries_.push_back(loopframe);
  tree_.reset();
}

bool LoopCandidates::contains(std::uint64_t id) const {
  return slot_of_id_.count(id) != 0;
}

const Loopframe& LoopCandidates::get(std::uint64_t id) const {
  const auto it = slot_of_id_.find(id);
  if (it == slot_of_id_.end())
    throw std::invalid_argument("LoopCandidates: unknown loopframe " + std::to_string(id));
  return entries_[it->second];
}

void LoopCandidates::update_position(std::uint64_t id, const core::Vec3& position_world) {
  update_positions({{id, position_world}});
}

void LoopCandidates::update_positions(const std::map<std::uint64_t, core::Vec3>& positions_world) {
  for (const auto& [id, p] : positions_world) {
    get(id);
    if (!p.allFinite())
      throw std::invalid_argument("LoopCandidates::update_position: loopframe " +
                                  std::to_string(id) + " gets a non-finite position");
  }
  for (const auto& [id, p] : positions_world)
    entries_[slot_of_id_.at(id)].position_world = p;
  if (!positions_world.empty()) tree_.reset();
}

void LoopCandidates::rebuild_if_needed() const {
  if (tree_ || entries_.empty()) return;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(entries_.size());
  for (const Loopframe& l : entries_)
    cloud->push_back(pcl::PointXYZ(float(l.position_world.x()), float(l.position_world.y()),
                                   float(l.position_world.z())));
  auto tree = std::make_unique<Tree>();
  tree->kdtree.setSortedResults(false);  // sorted below, by the exact distance
  tree->kdtree.setInputCloud(cloud);
  tree_ = std::move(tree);
}

std::vector<LoopCandidate> LoopCandidates::query(const Loopframe& current,
                                                 const CandidateQuery& q) const {
  q.validate();
  if (!current.position_world.allFinite())
    throw std::invalid_argument("LoopCandidates::query: loopframe " + std::to_string(current.id) +
                                " has a non-finite position");
  std::vector<LoopCandidate> out;
  if (entries_.empty()) return out;
  rebuild_if_needed();

  // The tree holds floats: search a little wider, then filter by the exact distance.
  const double pad = 1e-3 + 1e-6 * current.position_world.norm();
  const pcl::PointXYZ center(float(current.position_world.x()), float(current.position_world.y()),
                             float(current.position_world.z()));
  std::vector<int> found;
  std::vector<float> sq_dist;
  tree_->kdtree.radiusSearch(center, q.radius_m + pad, found, sq_dist);

  const core::TimeNs gap_ns = core::from_seconds(q.min_time_gap_s);
  for (const int slot : found) {
    const Loopframe& l = entries_[std::size_t(slot)];
    if (l.id == current.id) continue;
    const double d = (l.position_world - current.position_world).norm();
    if (d > q.radius_m) continue;
    if (!l.stored) {
      const std::uint64_t di =
          l.index > current.index ? l.index - current.index : current.index - l.index;
      if (di <= q.skip_recent_count) continue;
      const core::TimeNs dt =
          l.stamp > current.stamp ? l.stamp - current.stamp : current.stamp - l.stamp;
      if (dt < gap_ns) continue;
    }
    out.push_back({l.id, d, l.stored});
  }
  std::sort(out.begin(), out.end(), [](const LoopCandidate& a, const LoopCandidate& b) {
    return a.distance_m != b.distance_m ? a.distance_m < b.distance_m : a.id < b.id;
  });
  if (q.max_candidates > 0 && out.size() > q.max_candidates) out.resize(q.max_candidates);
  return out;
}

std::vector<LoopCandidate> LoopCandidates::query(std::uint64_t current_id,
                                                 const CandidateQuery& q) const {
  return query(get(current_id), q);
}

}  // namespace rmgs::loop
