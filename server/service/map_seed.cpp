#include "service/map_seed.hpp"

#include <limits>
#include <map>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace rmgs::service {

std::size_t MapSeed::gaussians() const {
  std::size_t n = 0;
  for (const SeedSegment& s : segments)
    n += s.gaussians.size();
  return n;
}

std::size_t MapSeed::keyframes() const {
  std::size_t n = 0;
  for (const SeedSegment& s : segments)
    n += s.keyframes.size();
  return n;
}

MapSeed map_seed_from_store(storage::StoredMap stored) {
  constexpr std::uint64_t kMaxId = std::numeric_limits<std::uint32_t>::max();
  if (stored.next_segment_id > kMaxId)
    throw core::InputError("map " + stored.info.id + ": segment ids beyond 32 bits (" +
                           std::to_string(stored.next_segment_id) + ") cannot be extended");
  MapSeed seed;
  seed.next_segment_id = stored.next_segment_id;
  seed.next_keyframe_id = stored.next_keyframe_id;
  std::map<std::uint64_t, std::size_t> index;  // segment id → position in seed.segments
  const std::size_t coeffs = std::size_t(stored.gaussians.sh_coeffs()) * 3;
  for (const storage::SegmentInfo& info : stored.segments) {
    SeedSegment s;
    s.id = std::uint32_t(info.id);
    s.gaussians = map::Gaussians(stored.gaussians.sh_degree);
    const map::Gaussians& g = stored.gaussians;
    for (std::size_t i = info.gaussian_offset; i < info.gaussian_offset + info.gaussian_count; ++i)
      s.gaussians.push_back(g.means[i], g.log_scales[i], g.rotations[i], g.opacity_logits[i],
                            std::vector<float>(g.sh_of(i), g.sh_of(i) + coeffs));
    if (info.intrinsics)
      s.intrinsics = {info.intrinsics->fx, info.intrinsics->fy, info.intrinsics->cx,
                      info.intrinsics->cy};
    index[info.id] = seed.segments.size();
    seed.segments.push_back(std::move(s));
  }
  for (map::Keyframe& k : stored.keyframes) {
    const auto it = index.find(k.segment_id);
    if (it == index.end()) continue;  // its segment was not loaded
    SeedSegment& s = seed.segments[it->second];
    if (!(s.intrinsics.fx > 0) || !(s.intrinsics.fy > 0)) continue;  // no camera to train with
    if (k.rgb.empty()) continue;                                     // loaded without images
    s.keyframes.push_back(std::move(k));
  }
  return seed;
}

}  // namespace rmgs::service
