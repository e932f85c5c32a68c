#include "frontend/lidar/voxel_map.hpp"

#include <algorithm>
#include <cmath>

namespace rmgs::frontend {
namespace {

std::uint64_t mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

}  // namespace

std::size_t VoxelKeyHash::operator()(const VoxelKey& k) const noexcept {
  const std::uint64_t xy = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) << 32) |
                           static_cast<std::uint32_t>(k.y);
  return static_cast<std::size_t>(
      mix64(mix64(xy) ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z))));
}

VoxelMap::VoxelMap(VoxelMapConfig config) : config_(std::move(config)) {
  validate(config_);
}

VoxelKey VoxelMap::key_of(const core::Vec3& p) const {
  const double s = 1.0 / config_.voxel_size_m;
  return {static_cast<std::int32_t>(std::floor(p.x() * s)),
          static_cast<std::int32_t>(std::floor(p.y() * s)),
          static_cast<std::int32_t>(std::floor(p.z() * s))};
}

core::Vec3 VoxelMap::centre_of(const VoxelKey& k) const {
  return config_.voxel_size_m * core::Vec3(k.x + 0.5, k.y + 0.5, k.z + 0.5);
}

void VoxelMap::update(const VoxelPoint* points, std::size_t n) {
  const double half = 0.5 * config_.voxel_size_m;
  for (std::size_t i = 0; i < n; ++i) {
    const VoxelKey k = key_of(points[i].p);
    auto it = voxels_.find(k);
    if (it == voxels_.end()) it = voxels_.try_emplace(k, centre_of(k), half, 0).first;
    it->second.insert(points[i], config_);
  }
  const auto cap = static_cast<std::size_t>(config_.max_voxels);
  if (cap > 0 && voxels_.size() > cap) evict_farthest(cap - cap / 20);
}

FreeSpaceStats VoxelMap::update(const std::vector<VoxelPoint>& points,
                                const std::vector<FreeSpaceRay>& rays) {
  FreeSpaceStats st;
  if (!config_.free_space.enabled || rays.empty()) {
    update(points);
    return st;
  }
  ++scan_;
  std::vector<VoxelKey> to_clear;
  for (const FreeSpaceRay& ray : rays)
    st.passes += record_beam(ray, &to_clear);
  st.rays = rays.size();
  // Hits after the misses: a plane both seen through and hit in this scan (a beam beside
  // its edge) keeps no miss.
  update(points);
  const auto less = [](const VoxelKey& a, const VoxelKey& b) {
    return a.x != b.x ? a.x < b.x : (a.y != b.y ? a.y < b.y : a.z < b.z);
  };
  std::sort(to_clear.begin(), to_clear.end(), less);
  to_clear.erase(std::unique(to_clear.begin(), to_clear.end()), to_clear.end());
  for (const VoxelKey& k : to_clear) {
    const auto it = voxels_.find(k);
    if (it == voxels_.end()) continue;  // evicted by the cap
    st.planes_cleared += it->second.clear_seen_through(config_.free_space.clear_after_scans);
    if (it->second.holds_nothing()) {
      voxels_.erase(it);
      ++st.voxels_cleared;
    }
  }
  return st;
}

// Amanatides & Woo's voxel traversal from the beam's origin up to its return (or max_range_m).
std::size_t VoxelMap::record_beam(const FreeSpaceRay& ray, std::vector<VoxelKey>* to_clear) {
  const core::Vec3 d = ray.end - ray.origin;
  const double length = d.norm();
  if (!(length > 1e-6)) return 0;
  const core::Vec3 u = d / length;
  const double walk = std::min(length, config_.free_space.max_range_m);
  const double s = config_.voxel_size_m;
  VoxelKey k = key_of(ray.origin);
  std::int32_t* c[3] = {&k.x, &k.y, &k.z};
  int step[3];
  double t_next[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    const double inv = std::abs(u[a]) > 1e-12 ? 1.0 / std::abs(u[a]) : 1e300;
    step[a] = u[a] > 0 ? 1 : -1;
    const double edge = (u[a] > 0 ? *c[a] + 1 : *c[a]) * s;  // the next boundary on this axis
    t_next[a] = std::abs(u[a]) > 1e-12 ? std::abs(edge - ray.origin[a]) * inv : 1e300;
    t_delta[a] = s * inv;
  }
  std::size_t passes = 0;
  const int max_steps = 3 * static_cast<int>(walk / s) + 3;
  for (int i = 0; i < max_steps; ++i) {
    const auto it = voxels_.find(k);
    if (it != voxels_.end()) {
      const int n =
          it->second.record_beam(ray.origin, u, length, config_.free_space.margin_m, scan_);
      if (n > 0) {
        passes += std::size_t(n);
        to_clear->push_back(k);
      }
    }
    const int a =
        t_next[0] < t_next[1] ? (t_next[0] < t_next[2] ? 0 : 2) : (t_next[1] < t_next[2] ? 1 : 2);
    if (t_next[a] > walk) break;
    *c[a] += step[a];
    t_next[a] += t_delta[a];
  }
  return passes;
}

bool VoxelMap::match_in(const VoxelKey& key, const core::Vec3& p, const core::Mat3& cov_p,
                        PlaneMatch* best) const {
  const auto it = voxels_.find(key);
  return it != voxels_.end() && it->second.match(p, cov_p, config_.sigma_num, best);
}

bool VoxelMap::match(const core::Vec3& p, const core::Mat3& cov_p, PlaneMatch* out) const {
  out->probability = 0;
  const VoxelKey k = key_of(p);
  if (match_in(k, p, cov_p, out)) return true;
  // FAST-LIVO2's near-face rule: step to the neighbour on every axis where p lies more than a
  // quarter voxel from the centre.
  const core::Vec3 local = p - centre_of(k);
  const double quarter = 0.25 * config_.voxel_size_m;
  VoxelKey nb = k;
  std::int32_t* c[3] = {&nb.x, &nb.y, &nb.z};
  for (int a = 0; a < 3; ++a) {
    if (local[a] > quarter)
      ++*c[a];
    else if (local[a] < -quarter)
      --*c[a];
  }
  return nb != k && match_in(nb, p, cov_p, out);
}

std::size_t VoxelMap::slide(const core::Vec3& position) {
  position_ = position;
  if (!config_.sliding_enabled) return 0;
  if (slid_once_ && (position - last_slide_).norm() < config_.sliding_threshold_m) return 0;
  slid_once_ = true;
  last_slide_ = position;
  const double lim = config_.half_map_size_m;
  std::size_t dropped = 0;
  for (auto it = voxels_.begin(); it != voxels_.end();) {
    const core::Vec3 c = centre_of(it->first);
    if (((c - position).cwiseAbs().array() > lim).any()) {
      it = voxels_.erase(it);
      ++dropped;
    } else {
      ++it;
    }
  }
  return dropped;
}

std::size_t VoxelMap::evict_farthest(std::size_t keep) {
  if (voxels_.size() <= keep) return 0;
  scratch_.clear();
  scratch_.reserve(voxels_.size());
  for (const auto& kv : voxels_)
    scratch_.emplace_back((centre_of(kv.first) - position_).squaredNorm(), kv.first);
  const std::size_t drop = voxels_.size() - keep;
  // The `drop` farthest first.
  std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(drop) - 1,
                   scratch_.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t i = 0; i < drop; ++i)
    voxels_.erase(scratch_[i].second);
  return drop;
}

VoxelMapStats VoxelMap::stats() const {
  VoxelMapStats s;
  s.voxels = voxels_.size();
  // libstdc++ hash node: next pointer + value + cached hash; plus the bucket array.
  using Node = std::pair<const VoxelKey, VoxelOctree>;
  s.bytes = voxels_.bucket_count() * sizeof(void*) +
            voxels_.size() * (sizeof(Node) + sizeof(void*) + sizeof(std::size_t)) + sizeof(*this) +
            scratch_.capacity() * sizeof(scratch_[0]);
  for (const auto& kv : voxels_)
    kv.second.add_stats(&s);
  return s;
}

const VoxelOctree* VoxelMap::find(const VoxelKey& key) const {
  const auto it = voxels_.find(key);
  return it == voxels_.end() ? nullptr : &it->second;
}

}  // namespace rmgs::frontend
