// The bounding box of a map's means as a centre and a radius (half the diagonal), metres,
// for placing benchmark cameras around it. `g` must not be empty.
#pragma once

#include <Eigen/Core>

#include "map/gaussians.hpp"

namespace rmgs::bench {

struct MapBounds {
  Eigen::Vector3d centre;
  double radius = 0;
};

inline MapBounds map_bounds(const map::Gaussians& g) {
  Eigen::Vector3f lo = g.means.front(), hi = lo;
  for (const auto& m : g.means) {
    lo = lo.cwiseMin(m);
    hi = hi.cwiseMax(m);
  }
  return {(0.5f * (lo + hi)).cast<double>(), 0.5 * double((hi - lo).norm())};
}

}  // namespace rmgs::bench
