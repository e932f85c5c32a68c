#include "loop/target_set.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rmgs::loop {

namespace {

// A view ready for the per-Gaussian test: world -> camera and the accepted pixel range.
struct PreparedView {
  Eigen::Matrix3d R_camera_world;
  core::Vec3 t_camera_world;
  core::Vec3 centre_world;
  double fx, fy, cx, cy;
  double u_min, u_max, v_min, v_max;  // u_min <= u < u_max
};

PreparedView prepare(const FrustumView& v, std::size_t i, const TargetSetConfig& config) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument("target_set: view " + std::to_string(i) + ": " + what);
  };
  if (v.width <= 0 || v.height <= 0) fail("image size must be positive");
  const PinholeIntrinsics& k = v.intrinsics;
  if (!std::isfinite(k.fx) || !std::isfinite(k.fy) || k.fx <= 0.0 || k.fy <= 0.0)
    fail("focal lengths must be finite and > 0");
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy)) fail("principal point must be finite");
  if (!v.T_world_camera.translation().allFinite() ||
      !v.T_world_camera.rotation().quaternion().coeffs().allFinite())
    fail("T_world_camera is not finite");
  const core::SE3 T_cw = v.T_world_camera.inverse();
  PreparedView p;
  p.R_camera_world = T_cw.rotation().matrix();
  p.t_camera_world = T_cw.translation();
  p.centre_world = v.T_world_camera.translation();
  p.fx = k.fx;
  p.fy = k.fy;
  p.cx = k.cx;
  p.cy = k.cy;
  p.u_min = -config.margin_px;
  p.u_max = v.width + config.margin_px;
  p.v_min = -config.margin_px;
  p.v_max = v.height + config.margin_px;
  return p;
}

}  // namespace

FrustumView frustum_view(const map::Keyframe& keyframe, const PinholeIntrinsics& intrinsics) {
  return FrustumView{keyframe.T_world_camera, keyframe.width, keyframe.height, intrinsics};
}

void TargetSetConfig::validate() const {
  if (!std::isfinite(d_max_m) || d_max_m <= 0.0)
    throw std::invalid_argument("TargetSetConfig.d_max_m must be finite and > 0");
  if (!std::isfinite(near_m) || near_m <= 0.0)
    throw std::invalid_argument("TargetSetConfig.near_m must be finite and > 0");
  if (!std::isfinite(margin_px))
    throw std::invalid_argument("TargetSetConfig.margin_px must be finite");
}

std::vector<std::size_t> target_set(const map::Gaussians& gaussians,
                                    const std::vector<std::uint32_t>& segment_ids,
                                    const std::vector<FrustumView>& views,
                                    const SegmentFilter& segments, const TargetSetConfig& config) {
  config.validate();
  const std::size_t n = gaussians.size();
  if (segment_ids.size() != n)
    throw std::invalid_argument("target_set: segment_ids has " +
                                std::to_string(segment_ids.size()) + " entries for " +
                                std::to_string(n) + " Gaussians");
  std::vector<PreparedView> prepared;
  prepared.reserve(views.size());
  for (std::size_t i = 0; i < views.size(); ++i)
    prepared.push_back(prepare(views[i], i, config));
  if (n == 0 || prepared.empty()) return {};

  std::vector<std::uint32_t> excluded = segments.excluded, only = segments.only;
  std::sort(excluded.begin(), excluded.end());
  std::sort(only.begin(), only.end());
  const double d2_max = config.d_max_m * config.d_max_m;

  std::vector<std::uint8_t> keep(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      if (std::binary_search(excluded.begin(), excluded.end(), segment_ids[i])) continue;
      if (!only.empty() && !std::binary_search(only.begin(), only.end(), segment_ids[i])) continue;
      const core::Vec3 mean = gaussians.means[i].cast<double>();
      if (!mean.allFinite()) continue;
      for (const PreparedView& v : prepared) {
        if ((mean - v.centre_world).squaredNorm() > d2_max) continue;
        const core::Vec3 pc = v.R_camera_world * mean + v.t_camera_world;
        if (pc.z() <= config.near_m) continue;
        const double u = v.fx * pc.x() / pc.z() + v.cx;
        const double w = v.fy * pc.y() / pc.z() + v.cy;
        if (u < v.u_min || u >= v.u_max || w < v.v_min || w >= v.v_max) continue;
        keep[i] = 1;
        break;
      }
    }
  });

  std::vector<std::size_t> indices;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) indices.push_back(i);
  return indices;
}

std::vector<std::size_t> target_set(const map::Gaussians& gaussians,
                                    const std::vector<std::uint32_t>& segment_ids,
                                    const std::vector<map::Keyframe>& keyframes,
                                    const PinholeIntrinsics& intrinsics,
                                    const SegmentFilter& segments, const TargetSetConfig& config) {
  std::vector<FrustumView> views;
  views.reserve(keyframes.size());
  for (const map::Keyframe& k : keyframes)
    views.push_back(frustum_view(k, intrinsics));
  return target_set(gaussians, segment_ids, views, segments, config);
}

std::vector<std::size_t> select_keyframes_around(const std::vector<map::Keyframe>& keyframes,
                                                 std::uint64_t loopframe_id,
                                                 const KeyframeNeighbourhood& neighbourhood) {
  const auto it = std::find_if(keyframes.begin(), keyframes.end(),
                               [&](const map::Keyframe& k) { return k.id == loopframe_id; });
  if (it == keyframes.end())
    throw std::invalid_argument("select_keyframes_around: no keyframe with id " +
                                std::to_string(loopframe_id));
  const core::Vec3 centre = it->T_world_camera.translation();
  struct Near {
    std::size_t position;
    bool is_loopframe;
    double distance;
    std::uint64_t id;
  };
  std::vector<Near> near;
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const double d = (keyframes[i].T_world_camera.translation() - centre).norm();
    const bool self = keyframes[i].id == loopframe_id && i == std::size_t(it - keyframes.begin());
    if (!self && neighbourhood.radius_m > 0.0 && !(d <= neighbourhood.radius_m)) continue;
    near.push_back({i, self, d, keyframes[i].id});
  }
  std::sort(near.begin(), near.end(), [](const Near& a, const Near& b) {
    if (a.is_loopframe != b.is_loopframe) return a.is_loopframe;
    if (a.distance != b.distance) return a.distance < b.distance;
    return a.id < b.id;
  });
  if (neighbourhood.max_count > 0 && near.size() > neighbourhood.max_count)
    near.resize(neighbourhood.max_count);
  std::vector<std::size_t> positions;
  positions.reserve(near.size());
  for (const Near& k : near)
    positions.push_back(k.position);
  return positions;
}

}  // namespace rmgs::loop
