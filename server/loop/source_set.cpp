#include "loop/source_set.hpp"

#include <cmath>
#include <stdexcept>
#include <unordered_set>

namespace rmgs::loop {

namespace {

// The indices i of g with keep(i) whose mean is near a keyframe (see the header).
template <typename Keep>
std::vector<std::size_t> near_keyframes_if(const map::Gaussians& g,
                                           const std::vector<map::Keyframe>& keyframes,
                                           double max_distance_m, Keep keep) {
  std::vector<Eigen::Vector3f> eyes;
  for (const map::Keyframe& k : keyframes)
    eyes.push_back(k.T_world_camera.translation().cast<float>());
  const float r2 = float(max_distance_m * max_distance_m);
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!keep(i)) continue;
    bool near = eyes.empty();
    for (const Eigen::Vector3f& e : eyes)
      if ((g.means[i] - e).squaredNorm() <= r2) {
        near = true;
        break;
      }
    if (near) out.push_back(i);
  }
  return out;
}

}  // namespace

std::vector<std::size_t> segment_source_set(const map::Gaussians& g,
                                            const std::vector<std::uint32_t>& segment_ids,
                                            std::uint32_t segment,
                                            const std::vector<map::Keyframe>& keyframes,
                                            double max_distance_m) {
  if (segment_ids.size() != g.size())
    throw std::invalid_argument("segment_source_set: " + std::to_string(segment_ids.size()) +
                                " segment ids for " + std::to_string(g.size()) + " Gaussians");
  return near_keyframes_if(g, keyframes, max_distance_m,
                           [&](std::size_t i) { return segment_ids[i] == segment; });
}

std::vector<std::size_t> near_keyframes(const map::Gaussians& g,
                                        const std::vector<map::Keyframe>& keyframes,
                                        double max_distance_m) {
  return near_keyframes_if(g, keyframes, max_distance_m, [](std::size_t) { return true; });
}

std::vector<std::size_t> thin_by_voxel(const map::Gaussians& g,
                                       const std::vector<std::size_t>& indices, double voxel_m) {
  if (!(voxel_m > 0)) throw std::invalid_argument("thin_by_voxel: voxel_m must be positive");
  struct Hash {
    std::size_t operator()(const Eigen::Vector3i& v) const {
      return std::size_t(v.x()) * 73856093u ^ std::size_t(v.y()) * 19349663u ^
             std::size_t(v.z()) * 83492791u;
    }
  };
  struct Eq {
    bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const { return a == b; }
  };
  std::unordered_set<Eigen::Vector3i, Hash, Eq> seen;
  seen.reserve(indices.size());
  std::vector<std::size_t> out;
  const float inv = float(1.0 / voxel_m);
  for (const std::size_t i : indices) {
    const Eigen::Vector3f& p = g.means.at(i);
    if (!p.allFinite()) continue;
    const Eigen::Vector3i key((p * inv).array().floor().cast<int>());
    if (seen.insert(key).second) out.push_back(i);
  }
  return out;
}

}  // namespace rmgs::loop
