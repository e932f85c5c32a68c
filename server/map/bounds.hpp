// The bounding box of a map's means as a centre and a radius (half the diagonal), metres,
// for placing cameras around it (benchmarks, tests). `g` must not be empty.
#pragma once

#include <Eigen/Core>

#include "map/gaussians.hpp"

namespace rmgs::map {

struct Bounds {
  Eigen::Vector3d centre;
  double radius = 0;
};

inline Bounds bounds_of(const Gaussians& g) {
  Eigen::Vector3f lo = g.means.front(), hi = lo;
  for (const auto& m : g.means) {
    lo = lo.cwiseMin(m);
    hi = hi.cwiseMax(m);
  }
  return {(0.5f * (lo + hi)).cast<double>(), 0.5 * double((hi - lo).norm())};
}

}  // namespace rmgs::map
