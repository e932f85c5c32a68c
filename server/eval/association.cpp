#include "eval/association.hpp"

#include <algorithm>

namespace rmgs::eval {

core::SE3 interpolate_pose(const core::SE3& A, const core::SE3& B, double a) {
  const core::Vec3 t = (1.0 - a) * A.translation() + a * B.translation();
  const core::Quat q = A.rotation().quaternion().slerp(a, B.rotation().quaternion());
  return core::SE3(core::SO3(q), t);
}

std::vector<PosePair> associate(const storage::TumTrajectory& gt, const storage::TumTrajectory& est,
                                const AssociationOptions& options) {
  std::vector<PosePair> pairs;
  if (gt.empty()) return pairs;
  pairs.reserve(est.size());
  const auto before = [](const storage::StampedPose& p, core::TimeNs t) { return p.stamp < t; };
  for (const storage::StampedPose& e : est) {
    const core::TimeNs t = e.stamp;
    // First gt sample with stamp >= t.
    const auto hi = std::lower_bound(gt.begin(), gt.end(), t, before);
    if (options.method == AssociationMethod::kInterpolate) {
      if (hi == gt.end()) continue;  // after the last gt sample
      if (hi->stamp == t) {
        pairs.push_back({t, hi->T_world_body, e.T_world_body});
        continue;
      }
      if (hi == gt.begin()) continue;  // before the first gt sample
      const auto lo = hi - 1;
      if (t - lo->stamp > options.max_dt || hi->stamp - t > options.max_dt) continue;
      const double a =
          static_cast<double>(t - lo->stamp) / static_cast<double>(hi->stamp - lo->stamp);
      pairs.push_back({t, interpolate_pose(lo->T_world_body, hi->T_world_body, a), e.T_world_body});
    } else {
      auto best = gt.end();
      if (hi != gt.begin()) best = hi - 1;
      if (hi != gt.end() && (best == gt.end() || hi->stamp - t < t - best->stamp)) best = hi;
      const core::TimeNs dt = best->stamp > t ? best->stamp - t : t - best->stamp;
      if (dt > options.max_dt) continue;
      pairs.push_back({t, best->T_world_body, e.T_world_body});
    }
  }
  return pairs;
}

}  // namespace rmgs::eval
