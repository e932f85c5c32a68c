#include "eval/rpe.hpp"

#include <stdexcept>
#include <utility>

#include "eval/ate.hpp"

namespace rmgs::eval {

RpeResult compute_rpe(const std::vector<PosePair>& pairs, double delta_m) {
  if (!(delta_m > 0)) throw std::invalid_argument("compute_rpe: delta_m must be positive");
  RpeResult r;
  r.delta_m = delta_m;
  // Cumulative gt path length at each pair.
  std::vector<double> dist(pairs.size(), 0.0);
  for (std::size_t i = 1; i < pairs.size(); ++i)
    dist[i] = dist[i - 1] +
              (pairs[i].T_world_gt.translation() - pairs[i - 1].T_world_gt.translation()).norm();
  std::vector<double> trans, rot;
  std::size_t j = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (j < i) j = i;
    while (j < pairs.size() && dist[j] - dist[i] < delta_m)
      ++j;
    if (j == pairs.size()) break;  // later i have even less path left
    const double length = dist[j] - dist[i];
    const core::SE3 rel_gt = pairs[i].T_world_gt.inverse() * pairs[j].T_world_gt;
    const core::SE3 rel_est = pairs[i].T_world_est.inverse() * pairs[j].T_world_est;
    const core::SE3 err = rel_gt.inverse() * rel_est;
    trans.push_back(err.translation().norm() / length * 100.0);
    rot.push_back(rotation_angle_deg(core::SO3(), err.rotation()) / length);
  }
  r.translation_pct = compute_error_stats(std::move(trans));
  r.rotation_deg_per_m = compute_error_stats(std::move(rot));
  return r;
}

}  // namespace rmgs::eval
