#include "storage/segment_bounds.hpp"

#include <algorithm>
#include <limits>
#include <vector>

namespace rmgs::storage {

std::optional<Box> segment_bounds(const map::Gaussians& g) {
  std::vector<core::Vec3> means;
  means.reserve(g.size());
  for (const auto& m : g.means)
    if (m.allFinite()) means.push_back(m.cast<double>());
  if (means.empty()) return std::nullopt;
  core::Vec3 median;
  std::vector<double> axis(means.size());
  for (int a = 0; a < 3; ++a) {
    for (std::size_t i = 0; i < means.size(); ++i)
      axis[i] = means[i][a];
    const auto mid = axis.begin() + std::ptrdiff_t(axis.size() / 2);
    std::nth_element(axis.begin(), mid, axis.end());
    median[a] = *mid;
  }
  const auto box_of = [&](double reach) {
    std::optional<Box> box;
    for (const core::Vec3& p : means) {
      if ((p - median).norm() > reach) continue;
      if (!box) {
        box = Box{p, p};
      } else {
        box->min = box->min.cwiseMin(p);
        box->max = box->max.cwiseMax(p);
      }
    }
    return box;
  };
  const std::optional<Box> near = box_of(kBoundsReachM);
  return near ? near : box_of(std::numeric_limits<double>::infinity());
}

std::optional<Box> merge(const std::optional<Box>& a, const std::optional<Box>& b) {
  if (!a) return b;
  if (!b) return a;
  return Box{a->min.cwiseMin(b->min), a->max.cwiseMax(b->max)};
}

}  // namespace rmgs::storage
