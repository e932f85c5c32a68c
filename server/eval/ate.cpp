#include "eval/ate.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.hpp"

namespace rmgs::eval {
namespace {

TimeRange range_of(const storage::TumTrajectory& t) {
  TimeRange r;
  r.poses = t.size();
  if (!t.empty()) {
    r.first = t.front().stamp;
    r.last = t.back().stamp;
  }
  return r;
}

std::string describe(const char* name, const TimeRange& r) {
  if (r.poses == 0) return std::string(name) + " has no poses";
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s: %zu poses, t = %.3f .. %.3f s", name, r.poses,
                core::to_seconds(r.first), core::to_seconds(r.last));
  return buf;
}

}  // namespace

double AteResult::duration_s() const {
  return pairs.empty() ? 0.0 : core::to_seconds(pairs.back().stamp - pairs.front().stamp);
}

double rotation_angle_deg(const core::SO3& a, const core::SO3& b) {
  constexpr double kDegPerRad = 57.29577951308232;
  return (a.inverse() * b).log().norm() * kDegPerRad;
}

AteResult compute_ate(const storage::TumTrajectory& gt, const storage::TumTrajectory& est,
                      const AteOptions& options) {
  AteResult r;
  r.options = options;
  r.gt_range = range_of(gt);
  r.est_range = range_of(est);
  r.pairs = associate(gt, est, options.association);
  if (r.pairs.size() < options.min_pairs) {
    char head[200];
    std::snprintf(head, sizeof head,
                  "only %zu of %zu estimated poses associate with the ground truth within "
                  "max-dt %.3f s (at least %zu needed); ",
                  r.pairs.size(), est.size(), core::to_seconds(options.association.max_dt),
                  options.min_pairs);
    std::string msg = head + describe("gt", r.gt_range) + "; " + describe("est", r.est_range);
    if (r.gt_range.poses && r.est_range.poses &&
        (r.est_range.last < r.gt_range.first || r.est_range.first > r.gt_range.last))
      msg += "; the time ranges do not overlap (same clock in both files?)";
    throw core::InputError(msg);
  }

  std::vector<core::Vec3> p_gt, p_est;
  p_gt.reserve(r.pairs.size());
  p_est.reserve(r.pairs.size());
  for (const PosePair& p : r.pairs) {
    p_gt.push_back(p.T_world_gt.translation());
    p_est.push_back(p.T_world_est.translation());
  }
  r.alignment = umeyama_alignment(p_gt, p_est, options.alignment);

  r.translation_errors_m.reserve(r.pairs.size());
  r.rotation_errors_deg.reserve(r.pairs.size());
  for (PosePair& p : r.pairs) {
    p.T_world_est = r.alignment.S_gt_est.apply(p.T_world_est);
    r.translation_errors_m.push_back(
        (p.T_world_gt.translation() - p.T_world_est.translation()).norm());
    r.rotation_errors_deg.push_back(
        rotation_angle_deg(p.T_world_gt.rotation(), p.T_world_est.rotation()));
  }
  r.translation_m = compute_error_stats(r.translation_errors_m);
  r.rotation_deg = compute_error_stats(r.rotation_errors_deg);
  return r;
}

}  // namespace rmgs::eval
